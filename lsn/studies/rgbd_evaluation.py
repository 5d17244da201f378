"""Held-out evaluation of the LSN detector on simulated rooms, and the side-by-side merge study.

Held-out frames come from :func:`lsn.sim.rooms.make_scene` (office, laboratory, corridor,
living room, entrance: a generator of rooms and furniture layouts the training set never
used) seen by a Kinect v1 model from a room corner 1.0-1.5 m high. Detections are matched
to people on the floor by Hungarian assignment within 0.5 m (:func:`lsn.eval.match_positions`).
A person counts when at least ``min_visible`` of their body is in sight (inside the field of
view and the depth range, and not hidden: :meth:`lsn.sim.camera.DepthCamera.in_sight_fraction`)
and they stand in the region of interest; a detection matched to a person that does not count
is neither a hit nor a false positive.

Categories: ``standing`` (standing and walking people), ``sitting`` (on the room's chairs,
sofas and benches), ``occluded`` (a standing person behind an 80 cm cupboard between them and
the camera, the paper's test).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError
from lsn.eval.matching import match_positions
from lsn.io.frames import RGBDFrame
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.sim.camera import DepthCamera, robot_camera_pose
from lsn.sim.occlusion import cupboard_between
from lsn.sim.people import make_person, place_group, random_pose_kwargs, sample_body
from lsn.sim.rooms import make_scene
from lsn.sim.scene import Scene
from lsn.studies.rgbd_training import _wall_objects

CATEGORIES = ("standing", "sitting", "occluded")
_ROOMS = ("office", "laboratory", "corridor", "living_room", "entrance")


@dataclass(frozen=True, eq=False)
class EvalSample:
    """One simulated frame and the people it is scored against.

    Attributes
    ----------
    frame : RGBDFrame
        The simulated frame (sensor-frame points, camera -> floor pose, per-pixel person ids).
    truths : ndarray of shape (k, 2)
        Floor (x, y) of the people a detector must find.
    dont_care : ndarray of shape (m, 2)
        Floor (x, y) of the people that do not count (too hidden, too far): a detection there
        is neither a hit nor a false positive.
    """

    frame: RGBDFrame
    truths: np.ndarray
    dont_care: np.ndarray


def _camera_pose(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    corners = [np.array([x, y]) for x in (lo[0] + 0.35, hi[0] - 0.35) for y in (lo[1] + 0.35, hi[1] - 0.35)]
    near = [c for c in corners if 1.5 <= np.linalg.norm(c - target) <= 4.5]
    c = near[int(rng.integers(len(near)))] if near else min(corners, key=lambda c: abs(np.linalg.norm(c - target) - 3.0))
    d = target - c
    yaw = math.atan2(d[1], d[0]) + float(rng.normal(0, 0.05))
    pose = robot_camera_pose(float(c[0]), float(c[1]), yaw, height=float(rng.uniform(1.0, 1.5)),
                             tilt=math.radians(float(rng.uniform(5, 18))))
    return pose, c


def held_out_frames(category: str, n_frames: int, seed: int = 1000, *, min_visible: float = 0.3) -> Iterator[EvalSample]:
    """Simulated frames of ``category`` (see module doc) with the people that count; a seed fixes them."""
    if category not in CATEGORIES:
        raise InputError(f"category must be one of {CATEGORIES}, got {category!r}")
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    made = 0
    while made < n_frames:
        kind = str(rng.choice(_ROOMS))
        if category == "standing":
            poses = [str(rng.choice(["standing", "walking"])) for _ in range(int(rng.integers(1, 4)))]
        elif category == "sitting":
            poses = ["sitting"] * int(rng.integers(1, 3))
        else:
            poses = ["standing"]
        try:
            scene = make_scene(kind, rng, poses=poses, ceiling=False)
        except InputError:
            continue  # no seat in this room for a sitter: draw another
        if not scene.people:
            continue
        target = np.mean([p.position[:2] for p in scene.people], axis=0)
        pose, cam_xy = _camera_pose(rng, np.asarray(scene.bounds_min), np.asarray(scene.bounds_max), target)
        if category == "occluded":
            person = scene.people[0]
            if np.linalg.norm(person.position[:2] - cam_xy) < 1.8:
                continue
            for obj in cupboard_between(person, cam_xy, height=0.8):
                scene.add(obj)
        frame = camera.render(scene, pose, rng, visibility=True)
        truths, dont = split_truth(camera, frame, min_visible)
        if not len(truths):
            continue
        made += 1
        yield EvalSample(frame, truths, dont)


def split_truth(camera: DepthCamera, frame: RGBDFrame, min_visible: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """Floor (x, y) of the people of ``frame`` that count, and of the others.

    A person counts when at least ``min_visible`` of the body is in sight of ``camera``
    (:meth:`lsn.sim.camera.DepthCamera.in_sight_fraction`) and 0.7-4.8 m away on the floor.

    Returns
    -------
    truths, dont_care : ndarray of shape (k, 2)
    """
    truths, dont = [], []
    for p in frame.people:
        dist = float(np.linalg.norm(p.position[:2] - frame.pose[:2, 3]))
        ok = camera.in_sight_fraction(frame, p) >= min_visible and 0.7 <= dist <= 4.8
        (truths if ok else dont).append(p.position[:2])
    return np.array(truths).reshape(-1, 2), np.array(dont).reshape(-1, 2)


def score(detector: SurfaceNormalDetector, sample: EvalSample, radius: float = 0.5) -> tuple[int, int, int]:
    """True positives, false negatives and false positives of ``detector`` on one frame.

    Detections are matched to ``sample.truths`` within ``radius`` m (Hungarian assignment); the
    unmatched ones within ``radius`` of a don't-care person are not false positives.
    """
    dets = detector.detect(sample.frame.points, pose=sample.frame.pose)
    pos = np.array([d.floor_position[:2] for d in dets]).reshape(-1, 2)
    m = match_positions(pos, sample.truths.reshape(-1, 2), radius)
    rest = pos[m.unmatched_detections]
    fp = len(rest)
    if len(sample.dont_care) and len(rest):
        fp = match_positions(rest, sample.dont_care.reshape(-1, 2), radius).n_false_positives
    return m.n_true_positives, m.n_false_negatives, fp


def evaluate(detector: SurfaceNormalDetector, frames: list[EvalSample], radius: float = 0.5) -> dict[str, float]:
    """Detection rate and false positives per frame on ``frames`` (:func:`score` summed)."""
    tp = fn = fp = 0
    for sample in frames:
        a, b, c = score(detector, sample, radius)
        tp, fn, fp = tp + a, fn + b, fp + c
    n = max(len(frames), 1)
    return {"frames": len(frames), "people": tp + fn, "detected": tp, "detection_rate": tp / max(tp + fn, 1),
            "false_positives": fp, "fp_per_frame": fp / n}


def side_by_side_frames(n_frames: int, seed: int = 2000, gap: tuple[float, float] = (0.4, 0.6)) -> Iterator[EvalSample]:
    """Two standing or walking people side by side, ``gap`` m apart (centre to centre), 1.5-4 m from the camera."""
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    for _ in range(n_frames):
        scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([8.0, 6.0, 2.6]))
        for obj in _wall_objects(8.0, 6.0):
            scene.add(obj)
        cam = np.array([0.4, 3.0])
        r = float(rng.uniform(1.5, 4.0))
        bearing = float(rng.uniform(-0.3, 0.3))
        centre = cam + r * np.array([math.cos(bearing), math.sin(bearing)])
        across = np.array([-math.sin(bearing), math.cos(bearing)])
        g = float(rng.uniform(*gap))
        facing = bearing + math.pi + float(rng.normal(0, 0.3))  # towards the camera, or walking along
        if rng.random() < 0.5:
            facing = bearing + math.pi / 2 * float(rng.choice([-1, 1]))
        pose_name = str(rng.choice(["standing", "walking"]))
        phase = float(rng.random())
        for pid, side in enumerate((-0.5, 0.5)):
            objs, truth = make_person(pid, sample_body(rng), pose_name, centre + side * g * across, facing,
                                      phase=(phase + 0.5 * pid) % 1.0, rng=rng)
            for o in objs:
                scene.add(o)
            scene.people.append(truth)
        pose = robot_camera_pose(float(cam[0]), float(cam[1]), 0.0, height=float(rng.uniform(1.0, 1.4)),
                                 tilt=math.radians(float(rng.uniform(5, 15))))
        frame = camera.render(scene, pose, rng, visibility=False)
        yield EvalSample(frame, np.array([p.position[:2] for p in scene.people]), np.zeros((0, 2)))


def group_frames(n_frames: int, seed: int = 4000, *, sizes: tuple[int, ...] = (2,),
                 spacing: tuple[float, float] = (0.35, 0.6), arrangement: str = "auto",
                 min_visible: float = 0.3) -> Iterator[EvalSample]:
    """Groups of people standing close together (touching shoulders or arms), 1.8-4 m from the camera.

    Each frame holds one group of a size drawn from ``sizes``, placed by :func:`lsn.sim.people.place_group`
    (neighbours' hip centres ``spacing`` m apart; side by side in a line facing any way, or a circle
    facing its centre), standing with random arms, in an otherwise empty room; a robot camera
    1.0-1.5 m high, 5-15 deg down, at any bearing to the line. People hidden behind others (under
    ``min_visible`` in sight) do not count.
    """
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    made = 0
    while made < n_frames:
        n = int(rng.choice(sizes))
        scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([9.0, 8.0, 2.6]))
        for obj in _wall_objects(9.0, 8.0):
            scene.add(obj)
        cam = np.array([0.4, 4.0])
        r = float(rng.uniform(1.8, 4.0))
        bearing = float(rng.uniform(-0.3, 0.3))
        centre = cam + r * np.array([math.cos(bearing), math.sin(bearing)])
        for pid, (xy, yaw) in enumerate(place_group(rng, n, centre, spacing, arrangement=arrangement)):
            pose_name = "standing" if rng.random() < 0.7 else "walking"
            objs, truth = make_person(pid, sample_body(rng), pose_name, xy, yaw, **random_pose_kwargs(pose_name, rng))
            for o in objs:
                scene.add(o)
            scene.people.append(truth)
        pose = robot_camera_pose(float(cam[0]), float(cam[1]), 0.0, height=float(rng.uniform(1.0, 1.5)),
                                 tilt=math.radians(float(rng.uniform(5, 15))))
        frame = camera.render(scene, pose, rng, visibility=True)
        truths, dont = split_truth(camera, frame, min_visible)
        if not len(truths):
            continue
        made += 1
        yield EvalSample(frame, truths, dont)


def group_rates(detector: SurfaceNormalDetector, frames: list[EvalSample], radius: float = 0.5) -> dict[str, float]:
    """:func:`evaluate` plus the share of frames in which every person that counts was found (``all_found_rate``)."""
    tp = fn = fp = all_found = 0
    for sample in frames:
        a, b, c = score(detector, sample, radius)
        tp, fn, fp, all_found = tp + a, fn + b, fp + c, all_found + (b == 0)
    n = max(len(frames), 1)
    return {"frames": len(frames), "people": tp + fn, "detected": tp, "detection_rate": tp / max(tp + fn, 1),
            "false_positives": fp, "fp_per_frame": fp / n, "all_found_rate": all_found / n}


def merge_rates(detector: SurfaceNormalDetector, frames: list[EvalSample]) -> dict[str, dict[str, float]]:
    """Per assembly rule: fraction of side-by-side pairs reported as one merged person, and as two people.

    A detection is *merged* when at least 20 % of its points lie on each of the two people
    (from the per-pixel person ids); *both found* means two detections each matching one person.
    """
    out = {}
    for rule in ("paper", "chain"):
        cfg = dataclasses.replace(detector.config, assembly=dataclasses.replace(detector.config.assembly, rule=rule))
        det = SurfaceNormalDetector(cfg)
        det.classifier_ = detector.classifier_
        det.feature_names_ = detector.feature_names_
        det.training_ = detector.training_
        merged = two = 0
        for sample in frames:
            fr = sample.frame
            dets = det.detect(fr.points, pose=fr.pose, return_clusters=True)
            if not dets:
                continue
            seg = det.segment(fr.points, fr.pose)
            pid = fr.person_id.reshape(-1)[seg.index]
            point_cluster = seg.labels[seg.voxels.inverse]
            is_merged = False
            for d in dets:
                ids = pid[np.isin(point_cluster, d.cluster_ids)]
                share = [np.mean(ids == k) for k in (0, 1)]
                is_merged |= min(share) >= 0.2
            pos = np.array([d.floor_position[:2] for d in dets])
            if is_merged:
                merged += 1
            elif match_positions(pos, sample.truths, 0.5).n_true_positives == 2:
                two += 1
        n = max(len(frames), 1)
        out[rule] = {"frames": len(frames), "merged_rate": merged / n, "both_found_rate": two / n}
    return out


__all__ = ["CATEGORIES", "EvalSample", "evaluate", "group_frames", "group_rates", "held_out_frames", "merge_rates", "score",
           "side_by_side_frames", "split_truth"]
