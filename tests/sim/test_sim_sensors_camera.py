"""Depth camera model: geometry, noise statistics, quantisation, range limits, projector shadow."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim.camera import (
    KINECT_V1,
    KINECT_V1_LITERATURE,
    KINECT_V2,
    DepthCamera,
    DepthCameraConfig,
    camera_pose_looking_at,
    robot_camera_pose,
)
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject

_BOX = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                 [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def box(lo, hi) -> Mesh:
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0], [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    return Mesh(np.array(v, float), _BOX)


IDEAL = dataclasses.replace(
    KINECT_V1, noise_c0=0.0, noise_c1=0.0, noise_c2=0.0, disparity_step_px=0.0, depth_resolution=0.0, projector_baseline=0.0,
    edge_dropout_prob=0.0, grazing_start_deg=90.0, grazing_end_deg=90.0, falloff_start=8.0, colors=False,
    invalid_border=(0, 0, 0, 0),
)

# camera at 1.5 m looking along +x: optical x = -y world, optical y = -z world
POSE = camera_pose_looking_at(np.array([0.0, 0.0, 1.5]), np.array([1.0, 0.0, 1.5]))


def wall_scene(d: float) -> Scene:
    s = Scene("wall")
    s.add(SceneObject("wall", ObjectClass.WALL, box((d, -60.0, -40.0), (d + 0.3, 60.0, 40.0))))
    return s


def test_pose_helpers_give_optical_frames():
    np.testing.assert_allclose(POSE[:3, :3], [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-12)
    p = robot_camera_pose(1.0, 2.0, np.pi / 2, height=1.2, tilt=np.radians(20))
    np.testing.assert_allclose(p[:3, 3], [1.0, 2.0, 1.2])
    np.testing.assert_allclose(p[:3, 2], [0.0, np.cos(np.radians(20)), -np.sin(np.radians(20))], atol=1e-12)
    assert p[2, 1] < 0  # image y points down in the world
    np.testing.assert_allclose(p[:3, :3] @ p[:3, :3].T, np.eye(3), atol=1e-12)
    down = camera_pose_looking_at(np.array([0.0, 0.0, 3.0]), np.array([0.0, 0.0, 0.0]))
    np.testing.assert_allclose(down[:3, 2], [0, 0, -1], atol=1e-12)
    with pytest.raises(InputError):
        camera_pose_looking_at(np.zeros(3), np.zeros(3))


def test_wall_at_known_distance_and_ray_directions():
    frame = DepthCamera(IDEAL).render(wall_scene(2.5), POSE, np.random.default_rng(0))
    assert frame.points.shape == (480, 640, 3) and frame.points.dtype == np.float64
    assert frame.valid.all()
    np.testing.assert_allclose(frame.points[..., 2], 2.5, atol=1e-5)
    v, u = np.mgrid[0:480, 0:640]
    np.testing.assert_allclose(frame.points[..., 0] / frame.points[..., 2], (u - 319.5) / 525.0, atol=1e-6)
    np.testing.assert_allclose(frame.points[..., 1] / frame.points[..., 2], (v - 239.5) / 525.0, atol=1e-6)
    assert (frame.object_class == int(ObjectClass.WALL)).all() and (frame.person_id == -1).all()
    world, _, _ = frame.points_world()
    np.testing.assert_allclose(world[:, 0], 2.5, atol=1e-5)


def test_box_projects_where_it_should():
    s = wall_scene(6.0)
    # box centred at world (3, -0.5, 1.8): optical x = 0.5, y = -0.3, front face at 2.9 m
    s.add(SceneObject("box", ObjectClass.BOX, box((2.9, -0.6, 1.7), (3.1, -0.4, 1.9))))
    frame = DepthCamera(IDEAL).render(s, POSE, np.random.default_rng(0))
    on_box = frame.object_class == int(ObjectClass.BOX)
    vv, uu = np.nonzero(on_box & (np.abs(frame.points[..., 2] - 2.9) < 1e-4))  # the front face
    half = 525.0 * 0.1 / 2.9
    assert abs(uu.mean() - (319.5 + 525 * 0.5 / 2.9)) < 0.6
    assert abs(vv.mean() - (239.5 - 525 * 0.3 / 2.9)) < 0.6
    assert abs((uu.max() - uu.min() + 1) - 2 * half) <= 1.5
    assert abs((vv.max() - vv.min() + 1) - 2 * half) <= 1.5
    # the side face nearer the optical axis and the bottom face are seen too, 2.9 to 3.1 m away
    z_other = frame.points[on_box & (frame.points[..., 2] > 2.9 + 1e-4), 2]
    assert len(z_other) > 100 and z_other.max() <= 3.1 + 1e-5


def test_in_view_fraction_of_a_box():
    cam = DepthCamera(IDEAL)
    # the horizontal field of view ends at |y| = x * 320 / 525 (1.83 m at x = 3 m)
    edge = 3.0 * 320 / 525
    assert cam.in_view_fraction(POSE, (2.8, -0.25, 0.5), (3.2, 0.25, 1.5)) == 1.0
    half = cam.in_view_fraction(POSE, (2.8, -edge - 0.25, 0.5), (3.2, -edge + 0.25, 1.5))
    assert 0.4 <= half <= 0.6
    assert cam.in_view_fraction(POSE, (-3.2, -0.25, 0.5), (-2.8, 0.25, 1.5)) == 0.0  # behind the camera
    assert cam.in_view_fraction(POSE, (9.0, -0.25, 0.5), (9.4, 0.25, 1.5)) == 0.0  # beyond range_max (8 m)
    # a standing person 0.8 m in front, 0-1.8 m high: the camera at 1.5 m sees above 1.5 - 0.8 * 240 / 525 m only
    low = cam.in_view_fraction(POSE, (0.7, -0.2, 0.0), (0.9, 0.2, 1.8))
    assert 0.3 <= low <= 0.5


def slanted_wall(d: float, yaw_deg: float = 25.0) -> Scene:
    """A wall through (d, 0, 1.5) turned by ``yaw_deg`` about the vertical: its depth varies across the image."""
    a = np.radians(yaw_deg)
    along = np.array([np.sin(a), np.cos(a), 0.0]) * 40.0
    c = np.array([d, 0.0, 1.5])
    v = np.array([c - along + [0, 0, -20], c + along + [0, 0, -20], c + along + [0, 0, 20], c - along + [0, 0, 20]])
    s = Scene("slanted")
    s.add(SceneObject("wall", ObjectClass.WALL, Mesh(v, np.array([[0, 1, 2], [0, 2, 3]]))))
    return s


@pytest.mark.parametrize(("cfg", "d"), [(KINECT_V1, 1.0), (KINECT_V1, 2.0), (KINECT_V1, 4.0), (KINECT_V1_LITERATURE, 3.0)])
def test_depth_noise_follows_the_quadratic_model(cfg, d):
    """Residuals against the exact depth, in units of the model's sigma at that depth, have unit spread."""
    scene = slanted_wall(d)
    truth = DepthCamera(IDEAL).render(scene, POSE, np.random.default_rng(0)).points[100:380, 100:540, 2]
    cam = DepthCamera(dataclasses.replace(cfg, colors=False))
    rng = np.random.default_rng(1)
    z = cam.render(scene, POSE, rng, visibility=False).points[100:380, 100:540, 2]
    ok = np.isfinite(z)
    assert ok.mean() > 0.97
    r = (z[ok] - truth[ok]) / cfg.noise_sigma(truth[ok])
    assert abs(np.std(r) - 1.0) < 0.1
    assert abs(np.mean(r)) < 0.1
    assert 0.6 * d < truth.min() and truth.max() < 1.6 * d  # the wall's depth spans many quantisation steps


def test_noise_models_match_the_measured_and_the_literature_values():
    # fitted to the shared real clouds (results/sim_realism): 1.0 mm at 0.6-0.9 m, 22-27 mm at 5 m
    assert 0.0009 < KINECT_V1.noise_sigma(0.75) < 0.0012
    assert 0.020 < KINECT_V1.noise_sigma(5.0) < 0.027
    # Khoshelham & Elberink 2012 / Nguyen et al. 2012: ~2 mm at 1 m, ~4 cm at 5 m
    assert 0.0015 < KINECT_V1_LITERATURE.noise_sigma(1.0) < 0.0025
    assert 0.035 < KINECT_V1_LITERATURE.noise_sigma(5.0) < 0.045
    for cfg in (KINECT_V1, KINECT_V1_LITERATURE):  # both grow about as z^2
        assert 3.0 < cfg.noise_sigma(4.0) / cfg.noise_sigma(2.0) < 5.0


@pytest.mark.parametrize("d", [2.0, 4.0])
def test_disparity_quantisation_steps(d):
    cam = DepthCamera(dataclasses.replace(KINECT_V1, colors=False))
    z = cam.render(slanted_wall(d), POSE, np.random.default_rng(2), visibility=False).points[..., 2]
    levels, counts = np.unique(np.round(z[np.isfinite(z)], 7), return_counts=True)
    near = levels[(counts >= 50) & (np.abs(levels - d) < 0.2 * d)]  # the levels around d, each seen often
    steps = np.diff(near)
    mid = (near[1:] + near[:-1]) / 2
    expected = mid * mid / (8 * 0.075 * 580.0)  # 1/8 px disparity, 7.5 cm baseline, 580 px
    assert len(steps) >= 6
    np.testing.assert_allclose(steps, expected, atol=0.0011)  # then whole millimetres
    assert np.allclose(levels * 1000, np.round(levels * 1000), atol=1e-3)


def test_nothing_outside_the_range_limits():
    cam = DepthCamera(dataclasses.replace(KINECT_V1, colors=False))
    rng = np.random.default_rng(3)
    too_near = cam.render(wall_scene(0.3), POSE, rng)
    assert np.isnan(too_near.points).all() and (too_near.object_class == -1).all()
    too_far = cam.render(wall_scene(9.0), POSE, rng)
    assert np.isnan(too_far.points).all()
    fading = cam.render(wall_scene(6.0), POSE, rng)
    frac = fading.valid[17:-9, 8:-32].mean()  # inside the invalid border
    expected = (KINECT_V1.range_max - 6.0) / (KINECT_V1.range_max - KINECT_V1.falloff_start)
    assert abs(frac - expected) < 0.05  # returns fade out between falloff_start and range_max
    nothing = cam.render(Scene("empty"), POSE, rng)
    assert np.isnan(nothing.points).all() and (nothing.person_id == -1).all()


def test_projector_shadow_left_of_a_foreground_box():
    cfg = dataclasses.replace(IDEAL, projector_baseline=0.075)
    s = wall_scene(3.0)
    s.add(SceneObject("box", ObjectClass.BOX, box((1.0, -0.3, 1.2), (1.2, 0.3, 1.8))))
    frame = DepthCamera(cfg).render(s, POSE, np.random.default_rng(0))
    row = frame.points[240, :, 2]
    cls = frame.object_class[240]
    cols = np.flatnonzero(cls == int(ObjectClass.BOX))
    left, right = cols.min(), cols.max()
    gap_left = np.flatnonzero(np.isnan(row[:left]))
    expected = 525.0 * 0.075 * (1 / 1.0 - 1 / 3.0)
    assert abs(len(gap_left) - expected) <= 1.5
    assert gap_left.max() == left - 1  # the band touches the box
    assert np.isfinite(row[right + 1 :]).all()  # nothing missing to the right
    # a projector on the other side shadows the other side
    mirrored = DepthCamera(dataclasses.replace(cfg, projector_baseline=-0.075)).render(s, POSE, np.random.default_rng(0))
    row = mirrored.points[240, :, 2]
    assert np.isfinite(row[:left]).all()
    gap_right = np.flatnonzero(np.isnan(row[right + 1 :]))
    assert abs(len(gap_right) - expected) <= 1.5 and gap_right.min() == 0


def test_edge_dropout_and_flying_pixels():
    s = wall_scene(3.0)
    s.add(SceneObject("box", ObjectClass.BOX, box((1.0, -0.3, 1.2), (1.2, 0.3, 1.8))))
    rng = np.random.default_rng(4)
    ideal = DepthCamera(IDEAL).render(s, POSE, rng)
    drop = DepthCamera(dataclasses.replace(IDEAL, edge_dropout_prob=1.0)).render(s, POSE, rng)
    lost = ideal.valid & ~drop.valid
    assert 0 < lost.sum() < 0.05 * lost.size
    ys, xs = np.nonzero(lost)
    assert (np.abs(ideal.points[ys, xs, 2] - 1.0) < 0.01).mean() > 0.3  # both sides of the edge drop
    fly = DepthCamera(dataclasses.replace(IDEAL, flying_pixel_prob=1.0)).render(s, POSE, rng)
    assert fly.mixed.sum() > 0
    z = fly.points[fly.mixed, 2]
    assert (z >= 1.0 - 1e-6).all() and (z <= 3.0 + 1e-6).all()
    assert (fly.person_id[fly.mixed] == -1).all() and (fly.object_class[fly.mixed] == -1).all()


def test_invalid_border_of_a_registered_depth_image():
    frame = DepthCamera(dataclasses.replace(KINECT_V1, colors=False)).render(wall_scene(2.0), POSE, np.random.default_rng(6))
    v = frame.valid
    assert not v[:, :8].any() and not v[:, -32:].any() and not v[:17].any() and not v[-9:].any()
    assert v[17:-9, 8:-32].mean() > 0.99
    with pytest.raises(InputError, match="invalid_border"):
        DepthCameraConfig(invalid_border=(0, -1, 0, 0))


def test_kinect_v2_geometry_and_colour_image():
    cam = DepthCamera(KINECT_V2)
    assert KINECT_V2.intrinsics.width == 512 and KINECT_V2.intrinsics.height == 424
    fov_x = 2 * np.degrees(np.arctan(256 / KINECT_V2.intrinsics.fx))
    fov_y = 2 * np.degrees(np.arctan(212 / KINECT_V2.intrinsics.fy))
    assert abs(fov_x - 70.6) < 1e-6 and abs(fov_y - 60.0) < 1e-6
    frame = cam.render(wall_scene(2.0), POSE, np.random.default_rng(5))
    assert frame.points.shape == (424, 512, 3)
    assert abs(np.nanstd(frame.points[..., 2]) - KINECT_V2.noise_sigma(2.0)) < 0.3 * KINECT_V2.noise_sigma(2.0)
    assert frame.colors is not None and frame.colors.shape == (424, 512, 3) and frame.colors.dtype == np.uint8


def test_bad_configs_and_poses_are_refused():
    with pytest.raises(InputError):
        DepthCameraConfig(range_min=5.0, range_max=1.0)
    with pytest.raises(InputError):
        DepthCameraConfig(edge_dropout_prob=1.5)
    with pytest.raises(InputError, match="4x4"):
        DepthCamera().render(wall_scene(2.0), np.eye(3), np.random.default_rng(0))
    with pytest.raises(InputError, match="Scene or RayCaster"):
        DepthCamera().render("scene", POSE, np.random.default_rng(0))
