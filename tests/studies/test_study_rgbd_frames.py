"""One labelled RGB-D frame type: the simulator makes it, the detector trains on it, the evaluation scores it."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import lsn.io.frames
import lsn.rgbd
import lsn.sim
from lsn.rgbd import SurfaceNormalDetector
from lsn.sim.camera import DepthCamera, robot_camera_pose
from lsn.sim.rooms import make_scene
from lsn.studies.rgbd_evaluation import EvalSample, evaluate, held_out_frames, score, split_truth
from lsn.studies.rgbd_training import TrainingConfig, simulate_frames, training_set

PACKAGE = Path(lsn.io.frames.__file__).resolve().parents[1]


def test_the_package_defines_one_rgbd_frame_class_under_every_name():
    assert lsn.sim.RGBDFrame is lsn.rgbd.RGBDFrame is lsn.io.frames.RGBDFrame
    defined = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef) and node.name.endswith("Frame"):
                defined.setdefault(node.name, []).append(path.relative_to(PACKAGE.parent).as_posix())
    assert defined["RGBDFrame"] == ["lsn/io/frames.py"]
    assert not {"SimFrame", "EvalFrame", "BenchFrame"} & set(defined)


def test_a_hand_built_frame_needs_only_points_and_pose():
    pose = np.eye(4)
    pose[2, 3] = 1.0
    frame = lsn.rgbd.RGBDFrame(np.array([[0.0, 0.0, 2.0], [np.nan, np.nan, np.nan], [1.0, 0.0, 3.0]]), pose)
    assert frame.valid.tolist() == [True, False, True]
    world, pid, cls = frame.points_world()
    np.testing.assert_allclose(world, [[0.0, 0.0, 3.0], [1.0, 0.0, 4.0]])
    assert pid.tolist() == cls.tolist() == [-1, -1]
    assert frame.people == [] and frame.visible_fraction == {}


def test_the_simulated_frame_trains_the_detector_as_the_training_study_counts_it():
    cfg = TrainingConfig(n_negative_frames=1, n_room_negative_frames=1, n_positive_frames=2, n_placement_frames=0, seed=3)
    frames = [frame for _, frame in simulate_frames(cfg)]
    assert all(type(f) is lsn.rgbd.RGBDFrame for f in frames)
    det = SurfaceNormalDetector().fit(frames)
    _, y, counts = training_set(SurfaceNormalDetector(), cfg)
    # nobody in the people-free frames, so fit's labels from frame.person_id are the study's
    assert det.training_["n_positive"] == counts["positives"] == int((y == 1).sum()) > 0
    assert det.training_["n_negative"] == int((y == 0).sum()) > 0


def _one_person_3m_ahead():
    """A laboratory with one standing person, seen 3 m ahead by a Kinect v1 1.2 m up: (camera, frame, person x, y)."""
    rng = np.random.default_rng(4)
    scene = make_scene("laboratory", rng, poses=["standing"], ceiling=False)
    person = scene.people[0].position[:2]
    camera = DepthCamera()
    cam_xy = person - np.array([3.0, 0.0])
    frame = camera.render(scene, robot_camera_pose(float(cam_xy[0]), float(cam_xy[1]), 0.0, height=1.2), rng)
    return camera, frame, person


def test_the_simulated_frame_is_what_the_evaluation_scores():
    camera, frame, person = _one_person_3m_ahead()
    assert isinstance(frame, lsn.rgbd.RGBDFrame)
    truths, dont = split_truth(camera, frame)
    np.testing.assert_allclose(truths, [person])  # in full view, 3 m ahead
    sample = EvalSample(frame, truths, dont)
    detector = SurfaceNormalDetector.default()
    assert score(detector, sample) == (1, 0, 0)
    res = evaluate(detector, [sample])
    assert (res["people"], res["detected"], res["false_positives"]) == (1, 1, 0)
    held = list(held_out_frames("standing", 2, seed=5))
    assert len(held) == 2 and all(type(s.frame) is lsn.rgbd.RGBDFrame for s in held)
    res = evaluate(detector, held)
    assert (res["people"], res["detected"], res["false_positives"]) == (2, 2, 0)


def test_placement_frames_never_put_the_camera_inside_furniture():
    # seed 9400 drew a room corner that a shelf filled for the 9th robot frame: the camera stood inside it and saw
    # nothing, and the evaluation's detector refused the empty cloud; such a draw is now made again
    import numpy as np

    from lsn.studies.rgbd_evaluation import placement_frames

    frames = list(placement_frames("robot", 9, seed=9400))
    assert len(frames) == 9
    assert min(np.isfinite(s.frame.points).all(axis=-1).mean() for s in frames) > 0.2


def test_the_evaluation_with_the_floor_found_scores_in_the_true_floor_frame():
    """``floor="auto"``: the detector fits the floor itself (as ``lsn detect rgbd`` does), and its people are mapped
    into the simulator's floor frame through the true camera pose, not read in the frame of its own fit."""
    import dataclasses

    from lsn.rgbd.floor import plane_of_pose
    from lsn.studies.rgbd_evaluation import detect_frame, sequence_rates

    camera, frame, person = _one_person_3m_ahead()
    sample = EvalSample(frame, *split_truth(camera, frame))
    detector = SurfaceNormalDetector.default()
    dets, pos, failed = detect_frame(detector, frame, "auto")
    assert not failed and len(dets) == 1
    np.testing.assert_allclose(pos[0], person, atol=0.15)  # the room's frame: the person is 3 m ahead of the camera
    assert np.linalg.norm(dets[0].floor_position[:2] - person) > 1.0  # the fit's own frame is another
    assert plane_of_pose(detector.last_pose_)[3] == pytest.approx(1.2, abs=0.03)  # its own floor: 1.2 m below
    assert score(detector, sample, floor="auto") == (1, 0, 0)
    res = evaluate(detector, [sample], floor="auto")
    assert (res["detected"], res["false_positives"], res["floor_failures"], res["floor_wrong"]) == (1, 0, 0, 0)
    assert "floor_failures" not in evaluate(detector, [sample]) and "floor_wrong" not in evaluate(detector, [sample])
    # a frame without floor: nobody found, counted as a floor failure, not an error
    blind = dataclasses.replace(frame, points=np.where(frame.points[..., 1:2] > 0.0, np.nan, frame.points))
    res = evaluate(detector, [EvalSample(blind, sample.truths, sample.dont_care)], floor="auto")
    assert (res["detected"], res["floor_failures"]) == (0, 1)
    seq = sequence_rates(detector, [sample, EvalSample(blind, sample.truths, sample.dont_care)], floor="auto")
    assert seq["single"]["detected"] == 2 and seq["single"]["floor_failures"] == 0  # the tracker kept the floor


def test_a_floor_a_decimetre_or_five_degrees_off_is_wrong():
    from lsn.rgbd.floor import pose_from_plane
    from lsn.studies.rgbd_evaluation import wrong_floor

    true = pose_from_plane([0.0, -1.0, 0.0, 1.2], (0.0, 0.0, 1.0))

    def tilted(deg, height=1.2):
        a = np.radians(deg)
        return pose_from_plane([0.0, -np.cos(a), np.sin(a), height], (0.0, 0.0, 1.0))

    assert not wrong_floor(true, true) and not wrong_floor(tilted(0.0, 1.25), true) and not wrong_floor(tilted(4.0), true)
    assert wrong_floor(tilted(0.0, 1.35), true) and wrong_floor(tilted(6.0), true)
    assert wrong_floor(tilted(0.0, 0.4), true)  # a plane 0.4 m below the camera: the head of a person under it


def test_held_out_frames_render_with_the_camera_asked_for():
    from lsn.studies.rgbd_evaluation import EVAL_SENSORS

    default = next(held_out_frames("standing", 1, seed=5))
    same = next(held_out_frames("standing", 1, seed=5, camera=EVAL_SENSORS["kinect_v1"]))
    np.testing.assert_array_equal(default.frame.points, same.frame.points)  # the default is the Kinect v1
    tof = next(held_out_frames("standing", 1, seed=5, camera=EVAL_SENSORS["kinect_v2"]))
    assert default.frame.points.shape == (480, 640, 3) and tof.frame.points.shape == (424, 512, 3)


def test_the_eval_command_offers_every_camera_of_the_study():
    import argparse

    from lsn.cli.rgbd import _eval_arguments
    from lsn.studies.rgbd_evaluation import EVAL_SENSORS

    p = argparse.ArgumentParser()
    _eval_arguments(p)
    choices = next(a.choices for a in p._actions if a.dest == "sensor")
    assert tuple(choices) == tuple(EVAL_SENSORS)  # the CLI's list (kept free of imports) is the study's dict


def test_the_eval_command_offers_every_floor_of_the_study():
    import argparse

    from lsn.cli.rgbd import _eval_arguments
    from lsn.studies.rgbd_evaluation import FLOORS

    p = argparse.ArgumentParser()
    _eval_arguments(p)
    assert tuple(next(a.choices for a in p._actions if a.dest == "floor")) == FLOORS
