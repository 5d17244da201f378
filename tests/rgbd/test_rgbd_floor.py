"""Floor and sensor pose: transforms, planes of either sign, the floor found under a table."""

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.geometry import invert_pose, transform_points
from lsn.rgbd.floor import FloorConfig, estimate_floor, pose_from_plane
from lsn.sim.analytic_rgbd import AnalyticScene, Box, Camera, render


def _camera_plane(height: float, pitch_deg: float) -> np.ndarray:
    cam = Camera(height=height, pitch_deg=pitch_deg)
    pose = cam.pose()
    n = pose[2, :3]  # floor normal in the camera frame
    return np.array([*n, pose[2, 3]])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_pose_from_plane_puts_the_floor_at_zero_either_sign(sign):
    plane = _camera_plane(1.3, 20.0) * sign
    pose = pose_from_plane(plane)
    assert pose[2, 3] == pytest.approx(1.3)  # sensor height
    # a point on the floor, 2 m ahead in the floor frame, maps to z = 0
    cam = Camera(height=1.3, pitch_deg=20.0)
    floor_pt = np.array([[2.0, 0.5, 0.0]])
    in_cam = transform_points(floor_pt, invert_pose(cam.pose()))
    assert transform_points(in_cam, pose)[0, 2] == pytest.approx(0.0, abs=1e-9)
    # x of the floor frame is the camera's forward axis projected on the floor
    assert pose[0, :3] @ np.array([0, 0, 1.0]) > 0.9


def test_a_zero_plane_normal_is_refused():
    with pytest.raises(InputError, match="normal"):
        pose_from_plane([0.0, 0.0, 0.0, 1.0])


def test_floor_found_under_a_table_top_not_the_table():
    # a big table top fills half of the view; the floor is visible in front of it
    scene = AnalyticScene(boxes=[Box((2.0, -1.5, 0.0), (3.5, 1.5, 0.75))])
    cam = Camera(height=1.4, pitch_deg=30.0, scale=0.25)
    cloud, _, pose = render(scene, cam)
    world = transform_points(cloud.reshape(-1, 3), pose)
    assert np.mean(world[:, 2] > 0.74) > 0.1  # the table top is a large competing horizontal plane
    plane = estimate_floor(cloud.reshape(-1, 3))
    assert plane[3] == pytest.approx(1.4, abs=0.02)  # the floor, 1.4 m below; the table is 0.65 m below
    np.testing.assert_allclose(plane[:3], pose[2, :3], atol=0.02)


def test_floor_ignores_walls_and_errors_without_floor():
    # a wall straight ahead and nothing else: no floor
    wall = np.stack(np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40)), -1).reshape(-1, 2)
    pts = np.c_[wall, np.full(len(wall), 3.0)]
    with pytest.raises(InputError, match="no floor"):
        estimate_floor(pts, FloorConfig(min_points=50))
    with pytest.raises(InputError):
        estimate_floor(np.full((100, 3), np.nan))
