"""A person's top is the top of a body: what reaches the ROI's ceiling and goes on 0.6 m above it
(a door frame, a shelf, a pillar) is no person (``DecisionConfig.goes_on_above``)."""

import dataclasses
import math

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.rgbd.config import DecisionConfig
from lsn.rgbd.detector import SurfaceNormalDetector


def _with_rule(det: SurfaceNormalDetector, above: float) -> SurfaceNormalDetector:
    cfg = det.config
    return SurfaceNormalDetector.default(dataclasses.replace(cfg, decision=dataclasses.replace(cfg.decision,
                                                                                                goes_on_above=above)))


def test_bad_settings_are_refused():
    with pytest.raises(InputError, match="goes_on_above"):
        DecisionConfig(goes_on_above=-0.1)
    with pytest.raises(InputError, match="goes_on_radius"):
        DecisionConfig(goes_on_radius=0.0)


def _column(lo: float, hi: float, centre=(3.0, 0.5), n: int = 400, seed: int = 0) -> np.ndarray:
    """Points (x, y, height above the ROI's top) of a 10 cm column from ``lo`` to ``hi`` m above the ROI's top."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-0.05, 0.05, (n, 2)) + centre, rng.uniform(lo, hi, n)])


def test_what_goes_on_to_the_band_top_is_a_structure_and_a_hand_or_a_lamp_is_not():
    from types import SimpleNamespace

    det = SurfaceNormalDetector.default()
    goes_on = det._goes_on_above
    ids = np.arange(3)
    # a structure: a chain of three clusters one above the other at (3.0, 0.5), its top in layer 7 (the ROI's last)
    post = SimpleNamespace(cluster_layers=np.array([5, 6, 7]), centres=np.array([[3.0, 0.52, 1.4], [3.02, 0.5, 1.6],
                                                                                [3.0, 0.5, 1.9]]))
    assert goes_on(post, ids, _column(0.0, 0.6))  # it goes on in every 10 cm up to 2.6 m
    assert goes_on(post, ids, _column(0.0, 0.6, centre=(3.1, 0.6)))  # ... leaning 14 cm off the chain
    assert not goes_on(post, ids, _column(0.0, 0.6, centre=(3.2, 0.7)))  # ... not above this chain (28 cm off)
    assert not goes_on(post, ids, _column(0.0, 0.45))  # a raised hand: ends at 2.45 m
    assert not goes_on(post, ids, _column(0.25, 0.6))  # a lamp hanging 25 cm above the ROI's top
    assert not goes_on(post, ids, np.vstack([_column(0.0, 0.2), _column(0.4, 0.6)]))  # a shelf, nothing, a cupboard
    assert not goes_on(post, ids, np.zeros((0, 3)))
    # a person reaching up a wall: the hand (top layer) at the wall, which goes on above it, the head 0.3 m from it
    reach = SimpleNamespace(cluster_layers=np.array([5, 6, 7]), centres=np.array([[3.3, 0.5, 1.4], [3.3, 0.5, 1.6],
                                                                                 [3.0, 0.5, 1.9]]))
    assert not goes_on(reach, ids, _column(0.0, 0.6))


def test_tall_people_raising_a_hand_are_still_found():
    """People of 1.90-1.95 m with a hand raised above the head (to 2.33 m), 3-3.6 m in front of a level camera
    1.6 m high that sees up to 2.9 m there: the rule keeps every one the detector finds without it, also
    those whose chain takes the arm in and reaches the ROI's 2 m."""
    from lsn.sim.camera import DepthCamera, robot_camera_pose
    from lsn.sim.people import make_person, sample_body
    from lsn.sim.scene import Scene

    det = SurfaceNormalDetector.default()
    assert det.config.decision.goes_on_above == 0.6  # the shipped default
    off = _with_rule(det, 0.0)
    camera = DepthCamera()
    found = {"on": 0, "off": 0}
    capped = 0
    for seed in range(200, 212):
        rng = np.random.default_rng(seed)
        scene = Scene(kind="tall person, hand raised")
        at = (float(rng.uniform(3.0, 3.6)), float(rng.uniform(-0.5, 0.5)))
        yaw = float(rng.uniform(-math.pi, math.pi))
        objs, truth = make_person(0, sample_body(rng, height_range=(1.90, 1.95)), "standing", at, yaw, arms="raised")
        scene.add_person(objs, truth)
        frame = camera.render(scene, robot_camera_pose(0.0, 0.0, 0.0, height=1.6, tilt=0.0), rng, visibility=False)
        for name, d in (("on", det), ("off", off)):
            people = d.detect(frame.points, pose=frame.pose)
            hit = [p for p in people if np.linalg.norm(p.floor_position[:2] - at) < 0.4]
            found[name] += bool(hit)
            capped += name == "on" and any(p.height >= 1.97 for p in hit)
    assert found["off"] >= 10
    assert found["on"] == found["off"]
    assert capped >= 1  # (seed 201: the arm in the chain, its top at the ROI's ceiling)


@pytest.mark.real_data
def test_a_door_frame_rising_through_the_roi_is_no_person(real_data):
    """office1 seen with its floor perturbed as another fit would give it (tilt 0.3 deg, 1 cm, the grid's phase;
    ``lsn.studies.rgbd_composite.jittered_empty_frames``): a structure 3.8 m away, floor to 2.75 m, 9 cm wide,
    reaches the 2 m ROI's top and the forest takes its chain for a person in 4 of 20 poses; above the ROI the
    cloud goes on to the top of the view, so the rule drops it, and leaves every other detection as it was."""
    from lsn.studies.rgbd_composite import jittered_empty_frames, load_backgrounds

    det = SurfaceNormalDetector.default()
    off = _with_rule(det, 0.0)
    capped = 0
    for f in jittered_empty_frames(load_backgrounds(["office"]), 20, seed=5):
        without = off.detect(f.frame.points, pose=f.frame.pose)
        with_rule = det.detect(f.frame.points, pose=f.frame.pose)
        tall = [p for p in without if p.height >= 1.97]
        capped += len(tall)
        assert all(np.linalg.norm(p.floor_position[:2] - [3.78, -0.79]) < 0.1 for p in tall)  # the door frame
        assert [(p.floor_position.tolist(), p.score) for p in with_rule] == [
            (p.floor_position.tolist(), p.score) for p in without if p.height < 1.97]
    assert capped >= 3
