"""The detector on analytic scenes: right count, positions in the caller's frame, every pose input."""

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.geometry import invert_pose, transform_points
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.rgbd.floor import plane_of_pose
from lsn.sim.analytic_rgbd import AnalyticScene, Box, Camera, Cylinder, render


def _three_people_scene():
    people = [Cylinder(2.2, -0.9, 0.2, 1.75, person_id=0), Cylinder(3.0, 0.2, 0.2, 1.65, person_id=1),
              Cylinder(2.0, 1.0, 0.2, 1.8, person_id=2)]
    furniture = [Box((3.5, -2.0, 0.0), (4.3, -1.2, 0.75)), Box((6.0, -4.0, 0.0), (6.2, 4.0, 2.6))]
    return AnalyticScene(furniture, people)


def test_three_cylinders_found_at_their_positions_in_the_camera_frame(analytic_detector):
    scene = _three_people_scene()
    cam = Camera(height=1.2, pitch_deg=8.0, yaw_deg=5.0, scale=0.5, noise=0.002)
    cloud, _, pose = render(scene, cam, np.random.default_rng(5))
    people = analytic_detector.detect(cloud, pose=pose)
    assert len(people) == 3
    truth = np.array([[c.x, c.y] for c in scene.cylinders])
    found = np.array([p.floor_position[:2] for p in people])
    d = np.linalg.norm(truth[:, None] - found[None], axis=2)
    assert np.all(d.min(axis=1) < 0.3)  # the visible surface's centroid lies ~ r/2 in front of the axis
    back = invert_pose(pose)
    for p in people:
        np.testing.assert_allclose(p.position, transform_points(p.floor_position[None], back)[0], atol=1e-9)
        assert p.box_min[2] < p.position[2] < p.box_max[2]  # camera frame: z is the depth
        assert 1.4 < p.height < 2.0 and p.n_clusters >= 3 and 0.5 <= p.score <= 1.0
    # the floor plane (either sign) and automatic floor give the same people
    for kwargs in ({"floor_plane": plane_of_pose(pose)}, {"floor_plane": -plane_of_pose(pose)}, {"auto_floor": True}):
        again = analytic_detector.detect(cloud, **kwargs)
        assert len(again) == 3
        np.testing.assert_allclose(sorted(p.position[0] for p in again), sorted(p.position[0] for p in people), atol=0.03)
    assert set(analytic_detector.timings_) >= {"roi", "voxel", "normals", "clusters", "features", "forest", "assembly"}
    assert set(analytic_detector.cpu_timings_) == set(analytic_detector.timings_)
    # one thread (no worker) finds exactly the same people as the default two
    assert analytic_detector.config.input.threads == 2
    single = dataclasses.replace(analytic_detector.config, input=dataclasses.replace(analytic_detector.config.input, threads=1))
    one = SurfaceNormalDetector(single)
    one.classifier_, one.feature_names_ = analytic_detector.classifier_, analytic_detector.feature_names_
    alone = one.detect(cloud, pose=pose)
    assert [p.n_clusters for p in alone] == [p.n_clusters for p in people]
    np.testing.assert_allclose([p.position for p in alone], [p.position for p in people], atol=1e-9)


def test_return_clusters_gives_points_of_each_person(analytic_detector):
    cloud, _, pose = render(_three_people_scene(), Camera(scale=0.5))
    people = analytic_detector.detect(cloud, pose=pose, return_clusters=True)
    assert len(people) == 3
    for p in people:
        assert len(p.clusters) == p.n_clusters >= 3
        assert len(p.points) >= sum(len(c) for c in p.clusters) > 0  # each voxel holds a point or more
        assert np.all(p.points >= p.box_min - 1e-9) and np.all(p.points <= p.box_max + 1e-9)


def test_bad_input_gives_clear_errors_or_nothing(analytic_detector):
    det = analytic_detector
    pose = Camera().pose()
    # no finite point, or fewer than a handful: the documented error, not "0 people"
    with pytest.raises(InputError, match="no finite point"):
        det.detect(np.zeros((0, 3)), pose=pose)
    with pytest.raises(InputError, match="no finite point"):
        det.detect(np.full((48, 64, 3), np.nan), pose=pose)
    with pytest.raises(InputError, match="no finite point"):
        det.detect(np.full((48, 64, 3), np.inf), floor_plane=(0.0, -1.0, 0.0, 1.0))
    with pytest.raises(InputError, match="only 1 finite point"):
        det.detect(np.array([[0.0, 0.0, 2.0]]), pose=pose)
    # only a floor: no clusters stand up, nobody
    floor_only, _, p2 = render(AnalyticScene(), Camera(scale=0.25))
    assert det.detect(floor_only, pose=p2) == []
    # everything 10 m away: empty after the ROI
    far = np.tile([0.0, 0.0, 10.0], (100, 1))
    assert det.detect(far, pose=pose) == []
    with pytest.raises(ValueError, match="shape"):
        det.detect(np.zeros((10, 2)), pose=pose)
    with pytest.raises(ValueError, match="dtype"):
        det.detect(np.zeros((10, 3), dtype=np.int32), pose=pose)
    cloud, _, p3 = render(_three_people_scene(), Camera(scale=0.25))
    with pytest.raises(ValueError, match="millimetres"):
        det.detect(cloud * 1000.0, pose=p3)
    with pytest.raises(ValueError, match="exactly one"):
        det.detect(cloud)
    with pytest.raises(ValueError, match="no floor"):
        det.detect(np.full((48, 64, 3), np.nan), auto_floor=True)
    with pytest.raises(ValueError, match="fit"):
        SurfaceNormalDetector().detect(cloud, pose=p3)


def test_two_people_side_by_side_stay_two(analytic_detector):
    # two 0.2 m cylinders 0.5 m apart (centre to centre), across the line of sight: a 10 cm gap
    scene = AnalyticScene([], [Cylinder(2.5, -0.25, 0.2, 1.75, person_id=0), Cylinder(2.5, 0.25, 0.2, 1.7, person_id=1)])
    cloud, _, pose = render(scene, Camera(scale=0.5, pitch_deg=8.0))
    people = analytic_detector.detect(cloud, pose=pose)
    assert len(people) == 2
    ys = sorted(p.floor_position[1] for p in people)
    assert ys[0] < -0.1 and ys[1] > 0.1


def test_detections_closer_than_min_separation_are_one_person():
    """A 3-cluster chain 0.2 m beside a 6-cluster one (a leg chained apart) is dropped; one
    0.45 m away (a second person) is kept; 0 keeps all."""
    from lsn.rgbd.detector import Detection, _suppress_close

    def det(x: float, n: int, score: float = 0.8) -> Detection:
        p = np.array([x, 0.0, 0.9])
        return Detection(p, p - 0.2, p + 0.2, 1.7, score, n, p)

    dets = [det(2.0, 3), det(2.2, 6), det(2.65, 4)]
    kept = _suppress_close(dets, 0.3)
    assert [d.n_clusters for d in kept] == [6, 4]
    assert len(_suppress_close(dets, 0.0)) == 3


def test_two_people_whose_torsos_touch_are_both_found_by_bridging():
    # two simulated people 0.55 m apart, 2.6 m in front of the camera: at arm and hip height
    # their surfaces touch and a layer or two hold one cluster over 0.8 m wide, which cuts both
    # chains; bridging those layers finds both people where they stand (without the cut of too-wide
    # clusters, which parts them by itself: tests/rgbd/test_rgbd_assembly_touching.py)
    import math

    from lsn.sim import geometry as g
    from lsn.sim.camera import DepthCamera, robot_camera_pose
    from lsn.sim.people import BodyShape, make_person
    from lsn.sim.scene import ObjectClass, Scene, SceneObject

    scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([8.0, 6.0, 2.6]))
    scene.add(SceneObject("floor", ObjectClass.FLOOR, g.box((-0.5, -0.5, -0.05), (8.5, 6.5, 0.0))))
    scene.add(SceneObject("wall", ObjectClass.WALL, g.box((8.0, 0.0, 0.0), (8.1, 6.0, 2.6))))
    truths = []
    for pid, y in enumerate((2.725, 3.275)):
        objs, truth = make_person(pid, BodyShape(height=1.75, build=0.5), "standing", (3.0, y), math.pi)
        for o in objs:
            scene.add(o)
        scene.people.append(truth)
        truths.append(truth.position[:2])
    pose = robot_camera_pose(0.4, 3.0, 0.0, height=1.2, tilt=math.radians(10))
    frame = DepthCamera().render(scene, pose, np.random.default_rng(0), visibility=False)
    found = {}
    # bridging alone (head_chain_score 0: no head-topped pairs), then the head-topped pairs alone (no bridging)
    for key, bridge, heads in (("none", 0, 0.0), ("bridge", 1, 0.0), ("heads", 0, 0.85)):
        det = SurfaceNormalDetector.default()
        assembly = dataclasses.replace(det.config.assembly, bridge_layers=bridge, head_chain_score=heads)
        det.config = dataclasses.replace(det.config, assembly=assembly,
                                         clustering=dataclasses.replace(det.config.clustering, split_width=0.0))
        found[key] = sorted(d.floor_position[:2].tolist() for d in det.detect(frame.points, pose=frame.pose))
    assert found["none"] == []
    # either way both are found where they stand: a chain bridged across the merged layers, or the chain of
    # shoulders and head above them
    for key in ("bridge", "heads"):
        assert len(found[key]) == 2
        for got, want in zip(found[key], sorted(t.tolist() for t in truths)):
            assert np.linalg.norm(np.array(got) - want) < 0.15


def test_two_touching_neighbours_closer_than_min_separation_are_both_kept():
    """Two people whose floor centroids come 0.25 m close (a cluster merged across both bodies pulls one) but whose
    clusters lie 0.4 m apart in the five layers both hold, both 1.7 m tall, are two people; a chain of legs and hips
    (top 1.1 m) beside its body, or one body found as two chains 0.15 m apart in the same layers, stays one."""
    from lsn.rgbd.config import DecisionConfig
    from lsn.rgbd.detector import Detection, _suppress_close

    def det(x: float, n: int, top: float = 1.7) -> Detection:
        p = np.array([x, 0.0, 0.9])
        return Detection(p, p - 0.2, p + 0.2, top, 0.8, n, p)

    def parts(layers, x: float):
        layers = np.asarray(layers)
        return layers, np.column_stack([np.full(len(layers), x), np.zeros(len(layers))])

    d = DecisionConfig()
    pair = [det(2.0, 7), det(2.25, 5)]
    two = [parts(range(7), 2.0), parts(range(2, 7), 2.4)]  # centroid at 2.25, clusters at 2.4
    assert len(_suppress_close(pair, 0.3, two, d)) == 2
    assert len(_suppress_close(pair, 0.3, two, DecisionConfig(side_by_side_layers=0))) == 1  # 0: the rule of before
    assert len(_suppress_close(pair, 0.3)) == 1
    legs = [det(2.0, 7), det(2.2, 3, top=1.1)]
    assert [x.n_clusters for x in _suppress_close(legs, 0.3, [parts(range(7), 2.0), parts(range(3), 2.4)], d)] == [7]
    twice = [parts(range(7), 2.0), parts(range(2, 7), 2.15)]
    assert [x.n_clusters for x in _suppress_close(pair, 0.3, twice, d)] == [7]
    with pytest.raises(InputError, match="side_by_side_layers"):
        DecisionConfig(side_by_side_layers=-1)
