"""Ground truth of the simulated sensors: labels lie on their surfaces, visible fractions, occlusion, seeds."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim.camera import KINECT_V1, KINECT_V2, DepthCamera, render_multi, robot_camera_pose, room_corner_poses
from lsn.sim.laser import LEG_TRACKER_SCANNER, Laser2D
from lsn.sim.occlusion import hidden_fraction, occlude_person
from lsn.sim.people import BodyShape, make_person
from lsn.sim.raycast import RayCaster
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject

_BOX = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
                 [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])


def box(lo, hi) -> Mesh:
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0], [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]]
    return Mesh(np.array(v, float), _BOX)


def room(people: list[tuple[float, float, str]], *, table: bool = True) -> Scene:
    """A 7 x 6 m room with a table and the given people (x, y, pose), ids 0, 1, ..."""
    s = Scene("test_room", bounds_min=np.array([-1.0, -3.0, 0.0]), bounds_max=np.array([6.0, 3.0, 2.6]))
    s.add(SceneObject("floor", ObjectClass.FLOOR, box((-1.0, -3.0, -0.1), (6.0, 3.0, 0.0))))
    s.add(SceneObject("back", ObjectClass.WALL, box((6.0, -3.0, 0.0), (6.2, 3.0, 2.6))))
    s.add(SceneObject("left", ObjectClass.WALL, box((-1.0, 3.0, 0.0), (6.0, 3.2, 2.6))))
    s.add(SceneObject("right", ObjectClass.WALL, box((-1.0, -3.2, 0.0), (6.0, -3.0, 2.6))))
    s.add(SceneObject("ceiling", ObjectClass.CEILING, box((-1.0, -3.0, 2.6), (6.0, 3.0, 2.7))))
    if table:
        s.add(SceneObject("table", ObjectClass.TABLE, box((4.0, 1.2, 0.7), (5.0, 2.2, 0.75))))
    for k, (x, y, pose) in enumerate(people):
        shape = BodyShape(height=1.6 + 0.1 * k, build=0.3 * k)
        objs, truth = make_person(k, shape, pose, (x, y), np.pi, phase=0.3)
        for o in objs:
            s.add(o)
        s.people.append(truth)
    return s


THREE = [(2.5, 0.0, "standing"), (3.5, 1.0, "walking"), (4.0, -1.2, "carrying")]
CAM = robot_camera_pose(0.0, 0.0, 0.0, height=1.1, tilt=np.radians(5))


def on_surface_tolerance(z: np.ndarray, cfg=KINECT_V1, n_sigma: float = 6.0) -> np.ndarray:
    """Noise bound: of 10^5 Gaussian points hundreds lie beyond 3 sigma, a few beyond 5, none beyond 6."""
    return n_sigma * cfg.noise_sigma(z) + cfg.quantisation_step(z) / 2 + cfg.depth_resolution / 2 + 1e-3


def per_label_distances(scene: Scene, pts: np.ndarray, pid: np.ndarray, cls: np.ndarray):
    """For every labelled point, the distance to the surfaces carrying its label (person id, else class)."""
    out = np.full(len(pts), np.inf)
    for k in np.unique(pid[pid >= 0]):
        sel = pid == k
        out[sel] = RayCaster([o for o in scene.objects if o.person_id == k]).distance(pts[sel])
    for c in np.unique(cls[(pid < 0) & (cls >= 0)]):
        sel = (pid < 0) & (cls == c)
        out[sel] = RayCaster([o for o in scene.objects if int(o.cls) == c and o.person_id < 0]).distance(pts[sel])
    return out


def test_every_camera_point_lies_on_the_surface_of_its_label():
    scene = room(THREE)
    frame = DepthCamera(KINECT_V1).render(scene, CAM, np.random.default_rng(0))
    pts, pid, cls = frame.points_world()
    assert set(np.unique(pid)) == {-1, 0, 1, 2}
    assert {int(ObjectClass.PERSON), int(ObjectClass.FLOOR), int(ObjectClass.WALL), int(ObjectClass.CARRIED)} <= set(
        np.unique(cls).tolist())
    assert (cls[pid >= 0] == int(ObjectClass.PERSON)).all()
    labelled = (pid >= 0) | (cls >= 0)
    assert labelled.all()  # no flying pixels in the Kinect v1 model: every valid point has a surface
    d = per_label_distances(scene, pts, pid, cls)
    z = frame.points[frame.valid][:, 2]
    assert (d < on_surface_tolerance(z)).all()
    assert np.mean(d > on_surface_tolerance(z, n_sigma=3.0)) < 0.003  # a Gaussian's share beyond 3 sigma
    on_people = pid >= 0
    assert (d[on_people] < on_surface_tolerance(z[on_people], n_sigma=3.0)).mean() > 0.997
    # and the instance masks are the person id image
    assert frame.instance_mask(1).sum() == (pid == 1).sum() > 500
    assert frame.colors is not None and (frame.colors[frame.instance_mask(0)] > 0).any()


def test_every_laser_point_lies_on_the_surface_of_its_label():
    scene = room(THREE)
    laser = Laser2D()
    frame = laser.render(scene, laser.pose_at(0.0, 0.0, 0.0), np.random.default_rng(1))
    pts, pid, cls = frame.points_world()
    assert set(np.unique(pid)) >= {0, 1, 2}
    good = ~frame.mixed[frame.scan.valid()]
    d = per_label_distances(scene, pts[good], pid[good], cls[good])
    assert (d < 4 * 0.015 + 0.002).all()
    assert np.mean(d > 3 * 0.015 + 0.001) < 0.01
    # the footprint model: a point is the mean range of its beam's sub-rays on one surface
    foot = Laser2D(LEG_TRACKER_SCANNER)
    frame = foot.render(scene, foot.pose_at(0.0, 0.0, 0.0), np.random.default_rng(1))
    pts, pid, cls = frame.points_world()
    assert set(np.unique(pid)) >= {0, 1, 2}
    good = ~frame.mixed[frame.scan.valid()]
    r = frame.scan.ranges[frame.scan.valid()][good]
    d = per_label_distances(scene, pts[good], pid[good], cls[good])
    sigma = LEG_TRACKER_SCANNER.noise_sigma + LEG_TRACKER_SCANNER.noise_sigma_per_m * r
    assert (d < 4 * sigma + r * np.tan(np.radians(0.5)) + LEG_TRACKER_SCANNER.mixed_gap).all()
    assert np.median(d) < 0.005


def test_every_multi_sensor_point_lies_on_the_surface_of_its_label():
    scene = room(THREE)
    poses = room_corner_poses(scene, 3)
    multi = render_multi(scene, poses, np.random.default_rng(2))
    assert len(multi.frames) == 3 and all(f.points.shape == (424, 512, 3) for f in multi.frames)
    assert len(multi.points) == 3 and len(multi.poses) == 3
    for f, p in zip(multi.frames, poses):
        np.testing.assert_array_equal(f.pose, p)
    pts, pid, cls = multi.merged()
    assert len(pts) == sum(int(f.valid.sum()) for f in multi.frames)
    clean = cls >= 0  # flying pixels carry no class
    assert 0 < (~clean).sum() < 0.02 * len(pts)
    d = per_label_distances(scene, pts[clean], pid[clean], cls[clean])
    z = np.concatenate([f.points[f.valid & (f.object_class >= 0)][:, 2] for f in multi.frames])
    assert (d < on_surface_tolerance(z, KINECT_V2)).all()
    assert set(multi.visible_fraction) == {0, 1, 2} and min(multi.visible_fraction.values()) > 0.5


def test_visible_fraction_of_people_in_the_open_is_one():
    scene = room([(2.0, -0.6, "standing"), (2.0, 0.6, "standing")], table=False)
    frame = DepthCamera().render(scene, CAM, np.random.default_rng(3))
    assert frame.visible_fraction == {0: 1.0, 1: 1.0}
    laser = Laser2D()
    lf = laser.render(scene, laser.pose_at(0.0, 0.0, 0.0), np.random.default_rng(3))
    assert lf.visible_fraction == {0: 1.0, 1: 1.0}
    # a person behind another is partly hidden, and outside the field of view is 0
    scene2 = room([(2.0, 0.0, "standing"), (3.5, 0.15, "standing"), (-0.5, 2.5, "standing")], table=False)
    f2 = DepthCamera().render(scene2, CAM, np.random.default_rng(3))
    assert f2.visible_fraction[0] == 1.0 and 0.0 < f2.visible_fraction[1] < 0.8 and f2.visible_fraction[2] == 0.0


@pytest.mark.parametrize("fraction", [0.5, 0.7])
def test_occlude_person_hides_the_asked_fraction_from_below(fraction):
    scene = room(THREE)
    rng = np.random.default_rng(4)
    occluded = occlude_person(scene, 0, CAM, fraction, rng)
    assert len(occluded.objects) == len(scene.objects) + 1 and len(scene.objects) == len(room(THREE).objects)
    cupboard = occluded.objects[-1]
    assert cupboard.cls == ObjectClass.OCCLUDER and cupboard.person_id == -1
    assert cupboard.mesh.vertices[:, 2].min() == 0.0  # it stands on the floor
    frame = DepthCamera().render(occluded, CAM, np.random.default_rng(5))
    assert abs(frame.visible_fraction[0] - (1.0 - fraction)) < 0.1
    assert abs(hidden_fraction(scene, 0, DepthCamera(), CAM, cupboard.mesh) - fraction) < 0.03
    # the hidden part is the lower body: what remains visible is the top
    pts, pid, _ = frame.points_world()
    assert pts[pid == 0, 2].min() > 0.5


def test_occlude_person_for_a_laser_slides_in_from_the_side():
    scene = room(THREE)
    laser = Laser2D()
    pose = laser.pose_at(0.0, 0.0, 0.0)
    occluded = occlude_person(scene, 0, pose, 0.5, np.random.default_rng(6), sensor=laser)
    frame = laser.render(occluded, pose, np.random.default_rng(7))
    assert abs(frame.visible_fraction[0] - 0.5) < 0.15  # few beams: one beam is ~8 % of a person at 2.5 m
    with pytest.raises(InputError):
        occlude_person(scene, 0, CAM, 1.5, np.random.default_rng(0))
    with pytest.raises(InputError, match="no person 7"):
        occlude_person(scene, 7, CAM, 0.5, np.random.default_rng(0))


def test_seeded_frames_repeat_and_differ_between_seeds():
    scene = room(THREE)
    cam = DepthCamera(dataclasses.replace(KINECT_V1, colors=False))
    a = cam.render(scene, CAM, np.random.default_rng(11))
    b = cam.render(scene, CAM, np.random.default_rng(11))
    c = cam.render(scene, CAM, np.random.default_rng(12))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.person_id, b.person_id)
    assert not np.array_equal(a.points, c.points, equal_nan=True)
    o1 = occlude_person(scene, 1, CAM, 0.5, np.random.default_rng(3))
    o2 = occlude_person(scene, 1, CAM, 0.5, np.random.default_rng(3))
    np.testing.assert_array_equal(o1.objects[-1].mesh.vertices, o2.objects[-1].mesh.vertices)


def test_a_still_camera_reusing_its_static_hits_renders_the_same_frames():
    base = room([], table=True)
    cam, ref = DepthCamera(), DepthCamera()
    for k, x in enumerate((2.0, 2.3, 2.6)):  # a person walking towards the camera's axis
        s = Scene(base.kind, objects=list(base.objects), people=[], bounds_min=base.bounds_min,
                  bounds_max=base.bounds_max)
        objs, truth = make_person(0, BodyShape(), "walking", (x, 0.3 * k - 0.3), np.pi, phase=0.2 * k)
        s.objects.extend(objs)
        s.people.append(truth)
        a = cam.render(s, CAM, np.random.default_rng(k))
        b = ref.render(s, CAM, np.random.default_rng(k), reuse_static=False)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.person_id, b.person_id)
        np.testing.assert_array_equal(a.object_class, b.object_class)
        assert a.visible_fraction == b.visible_fraction and (a.person_id == 0).sum() > 1000
    assert len(cam._static_hits) == 1  # the static room was cast once


def test_in_sight_fraction_counts_the_body_outside_the_image_as_unseen():
    # at x = 2 m the image ends about 1.2 m to the side; a person standing on that edge shows
    # its in-view half unhidden (visible_fraction 1.0) but only half of the body is in sight
    cam = DepthCamera()
    edge = 2.0 * 320 / 525
    scene = room([(2.0, 0.0, "standing"), (2.0, -edge, "standing")], table=False)
    frame = cam.render(scene, CAM, np.random.default_rng(3))
    centre, side = frame.people
    assert frame.visible_fraction[0] == 1.0 and frame.visible_fraction[1] > 0.9
    assert cam.in_sight_fraction(frame, side) < 0.7 * cam.in_sight_fraction(frame, centre)
    assert 0.3 <= cam.in_sight_fraction(frame, side) <= 0.65
