"""Composite frames: simulated people merged by depth into a people-free background cloud."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim.camera import KINECT_V1, DepthCamera, robot_camera_pose
from lsn.sim.composite import Background, composite, free_positions, load_background
from lsn.sim.geometry import box
from lsn.sim.people import make_person, sample_body
from lsn.sim.scene import ObjectClass, Scene, SceneObject

POSE = robot_camera_pose(0.0, 0.0, 0.0, height=1.2, tilt=np.radians(8))
QUIET = dataclasses.replace(KINECT_V1, colors=False, edge_dropout_prob=0.0)


def _background(rng: np.random.Generator, *, hole: bool = False, pillar: bool = False) -> Background:
    """A 'real' background rendered here: floor, a wall 5 m ahead, optionally a pillar 2 m ahead; a NaN hole."""
    scene = Scene(kind="bg")
    scene.add(SceneObject("floor", ObjectClass.FLOOR, box((-1.0, -4.0, -0.05), (6.0, 4.0, 0.0))))
    scene.add(SceneObject("wall", ObjectClass.WALL, box((5.0, -4.0, 0.0), (5.1, 4.0, 2.6))))
    if pillar:
        scene.add(SceneObject("pillar", ObjectClass.PILLAR, box((2.0, -0.15, 0.0), (2.3, 0.15, 2.6))))
    pts = DepthCamera(QUIET).render(scene, POSE, rng, visibility=False).points.copy()
    if hole:
        pts[100:300, 250:400] = np.nan  # the sensor saw nothing there (a window, a dark wall)
    return Background("test", pts, POSE)


def _person_scene(rng: np.random.Generator, xy=(3.5, 0.0)) -> Scene:
    scene = Scene(kind="people")
    objs, truth = make_person(0, sample_body(rng), "standing", np.array(xy), np.pi, rng=rng)
    for o in objs:
        scene.add(o)
    scene.people.append(truth)
    return scene


def test_person_in_front_of_the_wall_wins_and_keeps_its_noise():
    rng = np.random.default_rng(1)
    bg = _background(rng)
    fr = composite(bg, _person_scene(rng), rng, camera=DepthCamera(QUIET))
    on = fr.person_id == 0
    assert on.sum() > 2000  # a standing person 3.5 m away: thousands of pixels
    z = fr.points[..., 2][on]
    # nearer than the background behind them wherever it was measured: the wall 5 m ahead, the floor at the feet
    zb = bg.points[..., 2][on]
    assert np.all(np.isnan(zb) | (z < zb))
    assert np.mean(z < zb - 1.0) > 0.8
    # elsewhere the background is untouched, bit for bit (NaN where it was NaN)
    np.testing.assert_array_equal(fr.points[~on & (fr.object_class < 0)], bg.points[~on & (fr.object_class < 0)])
    assert fr.pose is not bg.pose and np.array_equal(fr.pose, bg.pose)
    # the simulated Kinect's depth steps on the person: depths come in disparity steps (~3 cm at 3.4 m)
    assert len(np.unique(np.round(z, 3))) < 40
    assert fr.visible_fraction[0] == pytest.approx(1.0, abs=0.05)


def test_a_missing_background_pixel_shows_the_person():
    rng = np.random.default_rng(2)
    bg = _background(rng, hole=True)
    fr = composite(bg, _person_scene(rng), rng, camera=DepthCamera(QUIET))
    hole = np.zeros(bg.points.shape[:2], dtype=bool)
    hole[100:300, 250:400] = True
    person_in_hole = (fr.person_id == 0) & hole
    assert person_in_hole.sum() > 500
    assert np.isfinite(fr.points[person_in_hole]).all()
    # and the rest of the hole stays missing
    assert np.isnan(fr.points[hole & (fr.person_id < 0)]).all()


def test_a_real_object_in_front_hides_the_person():
    rng = np.random.default_rng(3)
    bg = _background(rng, pillar=True)
    camera = DepthCamera(QUIET)
    free = _background(np.random.default_rng(3))
    seen = composite(free, _person_scene(np.random.default_rng(4)), np.random.default_rng(5), camera=camera)
    hid = composite(bg, _person_scene(np.random.default_rng(4)), np.random.default_rng(5), camera=camera)
    n_seen, n_hid = int((seen.person_id == 0).sum()), int((hid.person_id == 0).sum())
    assert n_hid < 0.6 * n_seen  # the 30 cm pillar 2 m ahead covers the middle of the body
    # where the pillar covers the person, the pillar's depth (~2 m) is kept
    covered = (seen.person_id == 0) & (hid.person_id < 0)
    assert covered.sum() > 1000
    assert np.nanmax(hid.points[..., 2][covered]) < 2.5
    assert hid.visible_fraction[0] == pytest.approx(seen.visible_fraction[0] * n_hid / n_seen)


def test_free_positions_keep_off_objects_and_need_seen_floor():
    bg = _background(np.random.default_rng(6), pillar=True)
    free = free_positions(bg)
    assert len(free) > 50
    # never within 0.3 m of the pillar's seen face (x = 2.0, y +-0.15) nor of the wall (x >= 5)
    near_pillar = (free[:, 0] > 1.7) & (free[:, 0] < 2.0) & (np.abs(free[:, 1]) < 0.45)
    assert not near_pillar.any()
    assert free[:, 0].max() < 4.75
    # and only where the floor was seen: nothing behind the pillar's shadow right behind it
    shadow = (free[:, 0] > 2.6) & (free[:, 0] < 3.0) & (np.abs(free[:, 1]) < 0.05)
    assert not shadow.any()


def test_background_shape_and_intrinsics_are_checked():
    with pytest.raises(InputError, match="organised"):
        Background("x", np.zeros((10, 3)), POSE)
    bg = _background(np.random.default_rng(7))
    other = DepthCamera(dataclasses.replace(KINECT_V1, intrinsics=KINECT_V1.intrinsics.scaled(0.5)))
    with pytest.raises(InputError, match="intrinsics"):
        composite(bg, _person_scene(np.random.default_rng(8)), np.random.default_rng(9), camera=other)


@pytest.mark.real_data
def test_office1_background(real_file):
    bg = load_background(real_file("rgbd", "pcl", "office1.pcd"))
    assert bg.camera_height == pytest.approx(1.36, abs=0.03)
    free = free_positions(bg)
    d = np.linalg.norm(free - bg.pose[:2, 3], axis=1)
    assert len(free) > 100
    assert 2.9 < d.min() and d.max() < 5.0  # the office's free floor: 3.1-4.8 m from the camera
