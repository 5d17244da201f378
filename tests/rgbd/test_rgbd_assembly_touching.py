"""Two simulated people standing shoulder to shoulder, touching: the shipped detector finds both.

Facing the camera 0.4-0.45 m apart (hip centres), their torsos and arms form one cluster 0.8-0.9 m
wide from the hips to the shoulders in every layer, too wide to be a person part: without the cut of
too-wide clusters (``split_width = 0``) neither chain survives.
"""

import dataclasses
import math

import numpy as np
import pytest

from lsn.eval.matching import match_positions
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.sim.camera import DepthCamera, robot_camera_pose
from lsn.sim.people import make_person, sample_body
from lsn.sim.scene import Scene


@pytest.fixture(scope="module")
def detector() -> SurfaceNormalDetector:
    return SurfaceNormalDetector.default()


def _pair(gap: float, distance: float):
    rng = np.random.default_rng(0)
    scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([8.0, 6.0, 2.6]))
    for pid, y in enumerate((3.0 - gap / 2, 3.0 + gap / 2)):
        objs, truth = make_person(pid, sample_body(rng), "standing", (0.4 + distance, y), math.pi, arms="down", rng=rng)
        for o in objs:
            scene.add(o)
        scene.people.append(truth)
    pose = robot_camera_pose(0.4, 3.0, 0.0, height=1.2, tilt=math.radians(10))
    frame = DepthCamera().render(scene, pose, np.random.default_rng(1), visibility=False)
    return frame, np.array([p.position[:2] for p in scene.people])


@pytest.mark.parametrize(("gap", "distance"), [(0.4, 2.0), (0.45, 3.0)])
def test_two_touching_people_are_two_detections(detector, gap, distance):
    frame, truth = _pair(gap, distance)
    people = detector.detect(frame.points, pose=frame.pose)
    pos = np.array([p.floor_position[:2] for p in people]).reshape(-1, 2)
    assert len(people) == 2
    assert match_positions(pos, truth, 0.25).n_true_positives == 2  # each within 25 cm of its own person
    c = detector.config
    whole = SurfaceNormalDetector.default(dataclasses.replace(c, clustering=dataclasses.replace(c.clustering, split_width=0.0)))
    assert len(whole.detect(frame.points, pose=frame.pose)) < 2  # the cut is what parts them


def _row(n: int, gap: float, distance: float, seed: int):
    rng = np.random.default_rng(seed)
    scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([8.0, 6.0, 2.6]))
    for pid in range(n):
        y = 3.0 + (pid - (n - 1) / 2) * gap
        objs, truth = make_person(pid, sample_body(rng), "standing", (0.4 + distance, y), math.pi, arms="down", rng=rng)
        for o in objs:
            scene.add(o)
        scene.people.append(truth)
    pose = robot_camera_pose(0.4, 3.0, 0.0, height=1.2, tilt=math.radians(5))
    frame = DepthCamera().render(scene, pose, np.random.default_rng(seed + 1), visibility=False)
    return frame, np.array([p.position[:2] for p in scene.people])


@pytest.mark.parametrize("seed", [0, 2, 5])
def test_a_row_of_five_shoulder_to_shoulder_is_five_people(detector, seed):
    # the real frame: five people facing the camera 0.45 m apart, 3.5 m away; from hips to shoulders they are
    # one cluster 2.3 m wide in four layers. The code of before (e96e4ec) found 4, 3 and 2 of them on these frames:
    # the legs chained the anchors and only the top two layers lay within reach of the heads
    frame, truth = _row(5, 0.45, 3.5, seed)
    people = detector.detect(frame.points, pose=frame.pose)
    pos = np.array([p.floor_position[:2] for p in people]).reshape(-1, 2)
    assert len(people) == 5
    assert match_positions(pos, truth, 0.25).n_true_positives == 5
    c = detector.config
    whole = SurfaceNormalDetector.default(dataclasses.replace(c, clustering=dataclasses.replace(c.clustering, split_width=0.0)))
    assert len(whole.detect(frame.points, pose=frame.pose)) <= 1
