"""lsn.geometry: the one pose check, the transforms, the camera intrinsics, and every caller using them."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import ConfigError, InputError
from lsn.geometry import (
    KINECT_V1,
    POSE_TOLERANCE,
    CameraIntrinsics,
    invert_pose,
    transform_points,
    validate_pose,
)


def _rigid(yaw: float = 0.7, pitch: float = -0.3, t: tuple[float, float, float] = (1.0, -2.0, 1.5)) -> np.ndarray:
    cz, sz, cy, sy = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ ry
    pose[:3, 3] = t
    return pose


def _reflected() -> np.ndarray:
    pose = _rigid()
    pose[:3, 2] *= -1  # orthonormal, determinant -1
    return pose


def _scaled() -> np.ndarray:
    pose = _rigid()
    pose[:3, :3] *= 1.01
    return pose


def _nan() -> np.ndarray:
    pose = _rigid()
    pose[1, 3] = np.nan
    return pose


def _last_row() -> np.ndarray:
    pose = _rigid()
    pose[3, 0] = 0.5
    return pose


BAD = {
    "reflection": (_reflected(), "determinant -1, a reflection"),
    "scale": (_scaled(), "not orthonormal"),
    "nan": (_nan(), "must be finite"),
    "last row": (_last_row(), r"last row is \[0.5, 0.0, 0.0, 1.0\], not 0 0 0 1"),
    "shape": (np.eye(4)[:3], r"must be a 4x4 matrix, got shape \(3, 4\)"),
    "dtype": (np.full((4, 4), "a"), "real numbers, got dtype <U1"),
}


def test_a_rigid_pose_passes_as_a_float64_copy():
    pose = _rigid()
    out = validate_pose(pose.astype(np.float32))
    assert out.dtype == np.float64 and out.shape == (4, 4)
    np.testing.assert_allclose(out, pose, atol=1e-7)
    mine = validate_pose(pose)
    mine[0, 3] = 99.0
    assert pose[0, 3] == 1.0  # a copy
    validate_pose(np.eye(4, dtype=np.int64))


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_poses_are_refused_naming_the_pose_and_the_problem(case):
    pose, problem = BAD[case]
    with pytest.raises(InputError, match=problem) as err:
        validate_pose(pose, "poses[3]")
    assert str(err.value).startswith("poses[3] must be")


def test_the_tolerance_of_the_rotation():
    nearly = np.eye(4)
    nearly[0, 1] = 0.4 * POSE_TOLERANCE  # R R^T off the identity by 0.4 tolerance: accepted
    validate_pose(nearly)
    nearly[0, 1] = 2 * POSE_TOLERANCE
    with pytest.raises(InputError, match=r"largest \|R R\^T - I\| entry 0.0002, tolerance 0.0001"):
        validate_pose(nearly)


def test_poses_rounded_to_four_decimals_or_float32_pass():
    # a camera pitched 27 deg down, written by hand with four decimals (cos 0.8910, sin 0.4540)
    typed = np.array([[1, 0, 0, 0], [0, 0.4540, 0.8910, 0], [0, -0.8910, 0.4540, 2.4], [0, 0, 0, 1]])
    np.testing.assert_array_equal(validate_pose(typed), typed)
    a = np.deg2rad(33.3)
    tf32 = np.array([[np.cos(a), -np.sin(a), 0, 1], [np.sin(a), np.cos(a), 0, 2], [0, 0, 1, 0.3], [0, 0, 0, 1]], np.float32)
    validate_pose(tf32)


def test_transform_and_invert_round_trip():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-5, 5, (200, 3))
    pose = _rigid()
    moved = transform_points(pts, pose)
    np.testing.assert_allclose(moved, pts @ pose[:3, :3].T + pose[:3, 3], atol=1e-12)
    np.testing.assert_allclose(transform_points(moved, invert_pose(pose)), pts, atol=1e-12)
    np.testing.assert_allclose(invert_pose(pose) @ pose, np.eye(4), atol=1e-12)
    validate_pose(invert_pose(pose))  # the inverse of a pose is a pose
    # float32 points give the float64 transform of their float32 values
    np.testing.assert_array_equal(transform_points(pts.astype(np.float32), pose),
                                  transform_points(pts.astype(np.float32).astype(np.float64), pose))


def test_intrinsics_validate_their_values():
    assert (KINECT_V1.width, KINECT_V1.height, KINECT_V1.fx, KINECT_V1.fy, KINECT_V1.cx, KINECT_V1.cy) == (
        640, 480, 525.0, 525.0, 319.5, 239.5)
    assert KINECT_V1 == CameraIntrinsics() and KINECT_V1.shape == (480, 640)
    for bad, msg in [({"fx": 0.0}, "fx must be finite and > 0"), ({"fy": -1.0}, "fy must be finite and > 0"),
                     ({"width": 0}, "width must be a positive integer"), ({"height": 2.5}, "height must be a positive"),
                     ({"cx": float("nan")}, "cx must be finite"), ({"cy": float("inf")}, "cy must be finite"),
                     ({"width": True}, "width must be a positive integer")]:
        with pytest.raises(InputError, match=msg):
            CameraIntrinsics(**bad)
    assert isinstance(CameraIntrinsics(width=np.int64(8), height=6, fx=4).width, int)
    # a config table gets the same checks
    from lsn.config import from_dict

    assert from_dict(CameraIntrinsics, {"width": 320, "height": 240, "cx": 159.5, "cy": 119.5}).fx == 525.0
    with pytest.raises(ConfigError, match="fx must be finite and > 0"):
        from_dict(CameraIntrinsics, {"fx": -5.0})


def test_projection_of_known_points_to_known_pixels():
    # 1 m right, 0.5 m up, 2 m ahead: u = 525 * 1 / 2 + 319.5, v = 525 * -0.5 / 2 + 239.5
    u, v, z = KINECT_V1.project(np.array([[1.0, -0.5, 2.0], [0.0, 0.0, 3.0], [0.0, 0.0, -1.0], [np.nan, 0, 1]]))
    np.testing.assert_allclose(u[:2], [582.0, 319.5])
    np.testing.assert_allclose(v[:2], [108.25, 239.5])
    np.testing.assert_allclose(z[:3], [2.0, 3.0, -1.0])
    assert np.isnan(u[2:]).all() and np.isnan(v[2]).all()  # behind the camera; NaN in, NaN out
    # every pixel's ray projects back onto its pixel
    rays = KINECT_V1.ray_directions()
    pu, pv, _ = KINECT_V1.project(rays.reshape(-1, 3) * 2.5)
    np.testing.assert_allclose(pu.reshape(480, 640), np.broadcast_to(np.arange(640.0), (480, 640)), atol=1e-9)
    np.testing.assert_allclose(pv.reshape(480, 640), np.broadcast_to(np.arange(480.0)[:, None], (480, 640)), atol=1e-9)
    with pytest.raises(InputError, match=r"shape \(n, 3\)"):
        KINECT_V1.project(np.zeros((4, 2)))


def test_scaled_intrinsics_keep_the_principal_point_centred():
    quarter = KINECT_V1.scaled(0.25)
    assert (quarter.width, quarter.height, quarter.fx, quarter.cx, quarter.cy) == (160, 120, 131.25, 79.5, 59.5)
    odd = KINECT_V1.scaled(0.33)  # 211.2 x 158.4 -> 211 x 158 pixels, centre (105, 78.5)
    assert (odd.width, odd.height, odd.cx, odd.cy) == (211, 158, 105.0, 78.5)
    with pytest.raises(InputError, match="scale factor"):
        KINECT_V1.scaled(0.0)


# ------------------------------------------------------------------ every caller uses the one check


def _entry_points():
    from lsn.laser.labelling import project
    from lsn.rgbd.detector import SurfaceNormalDetector
    from lsn.sim.raycast import check_pose
    from lsn.voxel.merge import MergeConfig, merge_clouds

    rgbd = SurfaceNormalDetector.default()
    cloud = np.zeros((10, 3))
    return {
        "pose": lambda pose: rgbd.detect(cloud, pose=pose),  # the RGB-D detector's sensor -> floor pose
        "poses[0]": lambda pose: merge_clouds([cloud], [pose], MergeConfig()),  # the voxel detector's merge
        "laser_to_camera": lambda pose: project(np.zeros((1, 2)), pose, KINECT_V1),  # laser auto-labelling
        "sensor pose": check_pose,  # every simulated sensor
    }


def test_every_detector_entry_point_gives_the_same_answer():
    entries = _entry_points()
    for case, (pose, _) in BAD.items():
        for name, call in entries.items():
            with pytest.raises(InputError) as want:
                validate_pose(pose, name)
            with pytest.raises(InputError) as got:
                call(pose)
            assert str(got.value) == str(want.value), (case, name)
    # a reflection, which the voxel merge used to take for a pose, is refused there too
    with pytest.raises(InputError, match=r"poses\[0\] must be a rigid transform: .* a reflection"):
        entries["poses[0]"](_reflected())
    # and a rigid pose passes every one of them
    for call in entries.values():
        call(_rigid())
