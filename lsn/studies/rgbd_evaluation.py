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

from lsn.errors import InputError, NoFloorError
from lsn.eval.matching import match_positions
from lsn.geometry import transform_points
from lsn.io.frames import RGBDFrame
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.rgbd.floor import FloorTracker, plane_of_pose
from lsn.sim.camera import DepthCamera, DepthCameraConfig, robot_camera_pose
from lsn.sim.motion import PeopleTrack, random_walkers
from lsn.sim.occlusion import cupboard_between
from lsn.sim.people import make_person, place_group, random_pose_kwargs, sample_body
from lsn.sim.rooms import make_scene
from lsn.sim.scene import Scene
from lsn.studies.rgbd_training import (
    CAMERAS,
    PLACEMENTS,
    SENSORS,
    add_desk_clutter,
    free_spot,
    placement_pose,
    saw_something,
    torso_clutter,
    walled_room,
)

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


#: Depth cameras the held-out frames can be rendered with (``lsn eval rgbd --sensor``): the training study's
#: :data:`~lsn.studies.rgbd_training.CAMERAS` (the shipped model saw the Kinect v1 and the Xtion, not the Kinect v2).
EVAL_SENSORS: dict[str, DepthCameraConfig] = CAMERAS


def held_out_frames(category: str, n_frames: int, seed: int = 1000, *, min_visible: float = 0.3,
                    camera: DepthCameraConfig | None = None) -> Iterator[EvalSample]:
    """Simulated frames of ``category`` (see module doc) with the people that count; a seed fixes them.

    ``camera``: the depth camera that renders them (default: the Kinect v1, ``lsn.sim.camera.KINECT_V1``).
    """
    if category not in CATEGORIES:
        raise InputError(f"category must be one of {CATEGORIES}, got {category!r}")
    rng = np.random.default_rng(seed)
    camera = DepthCamera() if camera is None else DepthCamera(camera)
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


FLOORS = ("known", "auto")
"""How an evaluation gives the detector its floor: the simulator's camera pose (``"known"``), or found in each
cloud as ``lsn detect rgbd`` does by default (``"auto"``: :func:`lsn.rgbd.floor.estimate_floor`, a
:class:`~lsn.rgbd.floor.FloorTracker` over a sequence); either way the detections are scored in the true floor frame."""


WRONG_FLOOR = (0.1, 5.0)
"""A floor found farther than this from the true one -- metres of sensor height, degrees of tilt -- is a wrong floor
(``floor_wrong`` of the ``floor="auto"`` rates): its frame's detections stand on another plane."""


def wrong_floor(found: np.ndarray, true: np.ndarray) -> bool:
    """Whether the sensor pose ``found`` puts the floor farther from that of ``true`` than :data:`WRONG_FLOOR`."""
    a, b = plane_of_pose(found), plane_of_pose(true)
    tilt = np.degrees(np.arccos(np.clip(a[:3] @ b[:3], -1.0, 1.0)))
    return bool(abs(a[3] - b[3]) > WRONG_FLOOR[0] or tilt > WRONG_FLOOR[1])


def _floor_was_wrong(detector: SurfaceNormalDetector, frame: RGBDFrame, floor: str, no_floor: bool) -> bool:
    """After :func:`detect_frame`: whether the floor the detector found for ``frame`` was a wrong one."""
    return floor != "known" and not no_floor and wrong_floor(detector.last_pose_, frame.pose)


def detect_frame(detector: SurfaceNormalDetector, frame: RGBDFrame, floor: str = "known",
                 tracker: FloorTracker | None = None) -> tuple[list, np.ndarray, bool]:
    """The detections of one frame, their (x, y) in the frame's true floor frame, and whether the floor was not found.

    ``floor="auto"`` fits the floor in the cloud (with ``tracker``: the sequence's floor); a frame whose fit fails
    (no floor in view or in the sequence so far) gives no detections.
    """
    if floor not in FLOORS:
        raise InputError(f"floor must be one of {FLOORS}, got {floor!r}")
    if floor == "known":
        dets = detector.detect(frame.points, pose=frame.pose)
        return dets, np.array([d.floor_position[:2] for d in dets]).reshape(-1, 2), False
    try:
        dets = (detector.detect(frame.points, auto_floor=True) if tracker is None
                else detector.detect(frame.points, floor_tracker=tracker))
    except NoFloorError:
        return [], np.zeros((0, 2)), True
    sensor = np.array([d.position for d in dets]).reshape(-1, 3)
    return dets, transform_points(sensor, frame.pose)[:, :2], False


def _counts(pos: np.ndarray, sample: EvalSample, radius: float) -> tuple[int, int, int]:
    """True positives, false negatives and false positives of detections at floor (x, y) ``pos`` on ``sample``."""
    m = match_positions(pos, sample.truths.reshape(-1, 2), radius)
    rest = pos[m.unmatched_detections]
    fp = len(rest)
    if len(sample.dont_care) and len(rest):
        fp = match_positions(rest, sample.dont_care.reshape(-1, 2), radius).n_false_positives
    return m.n_true_positives, m.n_false_negatives, fp


def score(detector: SurfaceNormalDetector, sample: EvalSample, radius: float = 0.5, floor: str = "known"
          ) -> tuple[int, int, int]:
    """True positives, false negatives and false positives of ``detector`` on one frame.

    Detections are matched to ``sample.truths`` within ``radius`` m (Hungarian assignment); the
    unmatched ones within ``radius`` of a don't-care person are not false positives. ``floor``: see :data:`FLOORS`.
    """
    return _counts(detect_frame(detector, sample.frame, floor)[1], sample, radius)


def evaluate(detector: SurfaceNormalDetector, frames: list[EvalSample], radius: float = 0.5,
             floor: str = "known") -> dict[str, float]:
    """Detection rate and false positives per frame on ``frames`` (:func:`score` summed); with ``floor="auto"`` also
    ``floor_failures``, the frames whose floor was not found (every person there missed), and ``floor_wrong``, those
    given a wrong floor (:func:`wrong_floor`)."""
    tp = fn = fp = failed = wrong = 0
    for sample in frames:
        _, pos, no_floor = detect_frame(detector, sample.frame, floor)
        a, b, c = _counts(pos, sample, radius)
        tp, fn, fp, failed = tp + a, fn + b, fp + c, failed + no_floor
        wrong += _floor_was_wrong(detector, sample.frame, floor, no_floor)
    n = max(len(frames), 1)
    out = {"frames": len(frames), "people": tp + fn, "detected": tp, "detection_rate": tp / max(tp + fn, 1),
           "false_positives": fp, "fp_per_frame": fp / n}
    if floor != "known":
        out["floor_failures"] = failed
        out["floor_wrong"] = wrong
    return out


def side_by_side_frames(n_frames: int, seed: int = 2000, gap: tuple[float, float] = (0.4, 0.6)) -> Iterator[EvalSample]:
    """Two standing or walking people side by side, ``gap`` m apart (centre to centre), 1.5-4 m from the camera."""
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    for _ in range(n_frames):
        scene = walled_room(8.0, 6.0)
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
            scene.add_person(objs, truth)
        pose = robot_camera_pose(float(cam[0]), float(cam[1]), 0.0, height=float(rng.uniform(1.0, 1.4)),
                                 tilt=math.radians(float(rng.uniform(5, 15))))
        frame = camera.render(scene, pose, rng, visibility=False)
        yield EvalSample(frame, np.array([p.position[:2] for p in scene.people]), np.zeros((0, 2)))


GROUP_SETS: tuple[tuple[str, dict], ...] = (
    ("pairs", {"sizes": (2,)}),
    ("groups_of_5", {"sizes": (5,)}),
    ("groups_3_6", {"sizes": (3, 4, 5, 6)}),
    # people posing in a row for the camera: shoulders and arms touch from hips to shoulders (a real
    # group of five at 0.45 m lost two people this way; the lines above turn their shoulders to fit)
    ("rows_3_6", {"sizes": (3, 4, 5, 6), "arrangement": "row", "spacing": (0.42, 0.55), "facing_spread": 30.0,
                  "distance": (2.0, 4.5)}),
)
"""The sets of ``lsn eval rgbd --groups``: name and :func:`group_frames` keywords."""


def group_frames(n_frames: int, seed: int = 4000, *, sizes: tuple[int, ...] = (2,),
                 spacing: tuple[float, float] = (0.35, 0.6), arrangement: str = "auto",
                 min_visible: float = 0.3, facing_spread: float | None = None,
                 distance: tuple[float, float] = (1.8, 4.0)) -> Iterator[EvalSample]:
    """Groups of people standing close together (touching shoulders or arms), 1.8-4 m from the camera.

    Each frame holds one group of a size drawn from ``sizes``, placed by :func:`lsn.sim.people.place_group`
    (neighbours' hip centres ``spacing`` m apart; side by side in a line facing any way, or a circle
    facing its centre; ``"row"``: a line whose members do not turn, shoulders and arms touching),
    standing with random arms, ``distance`` m from a robot camera 1.0-1.5 m high, 5-15 deg down, in an
    otherwise empty room; a line faces any way, or (``facing_spread``, deg) the camera within that
    spread. People hidden behind others (under ``min_visible`` in sight) do not count.
    """
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    made = 0
    while made < n_frames:
        n = int(rng.choice(sizes))
        scene = walled_room(9.0, 8.0)
        cam = np.array([0.4, 4.0])
        r = float(rng.uniform(*distance))
        bearing = float(rng.uniform(-0.3, 0.3))
        centre = cam + r * np.array([math.cos(bearing), math.sin(bearing)])
        face = None if facing_spread is None else bearing + math.pi + math.radians(float(rng.uniform(-1, 1)) * facing_spread)
        for pid, (xy, yaw) in enumerate(place_group(rng, n, centre, spacing, arrangement=arrangement, yaw=face)):
            pose_name = "standing" if rng.random() < 0.7 else "walking"
            objs, truth = make_person(pid, sample_body(rng), pose_name, xy, yaw, **random_pose_kwargs(pose_name, rng))
            scene.add_person(objs, truth)
        pose = robot_camera_pose(float(cam[0]), float(cam[1]), 0.0, height=float(rng.uniform(1.0, 1.5)),
                                 tilt=math.radians(float(rng.uniform(5, 15))))
        frame = camera.render(scene, pose, rng, visibility=True)
        truths, dont = split_truth(camera, frame, min_visible)
        if not len(truths):
            continue
        made += 1
        yield EvalSample(frame, truths, dont)


def group_rates(detector: SurfaceNormalDetector, frames: list[EvalSample], radius: float = 0.5,
                floor: str = "known") -> dict[str, float]:
    """:func:`evaluate` plus the share of frames in which every person that counts was found (``all_found_rate``)."""
    tp = fn = fp = all_found = 0
    for sample in frames:
        a, b, c = score(detector, sample, radius, floor)
        tp, fn, fp, all_found = tp + a, fn + b, fp + c, all_found + (b == 0)
    n = max(len(frames), 1)
    return {"frames": len(frames), "people": tp + fn, "detected": tp, "detection_rate": tp / max(tp + fn, 1),
            "false_positives": fp, "fp_per_frame": fp / n, "all_found_rate": all_found / n}


def placement_frames(placement: str, n_frames: int, seed: int = 5000, *, rooms: tuple[str, ...] = ("office", "laboratory"),
                     max_people: int = 5, desk_clutter: bool = True, min_visible: float = 0.3) -> Iterator[EvalSample]:
    """Offices and labs with desks, monitors, PC towers, chairs and shelves seen from a camera ``placement``.

    0-``max_people`` standing or walking people (frames without anyone count for false positives),
    :func:`add_desk_clutter` on the desks, a Kinect v1 or an Xtion (:data:`SENSORS`, one each frame) in a
    room corner looking at the room's centre, height, pitch and roll of :data:`PLACEMENTS`.
    """
    rng = np.random.default_rng(seed)
    cameras = {k: DepthCamera(dataclasses.replace(c, colors=False)) for k, c in SENSORS.items()}
    made = 0
    while made < n_frames:
        kind = str(rng.choice(rooms))
        n = int(rng.integers(0, max_people + 1))
        poses = [str(rng.choice(["standing", "walking", "walking"])) for _ in range(n)]
        scene = make_scene(kind if n else f"{kind}_empty", rng, poses=poses or None, ceiling=False)
        if desk_clutter:
            add_desk_clutter(scene, rng)
        lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
        target = np.mean([p.position[:2] for p in scene.people], axis=0) if scene.people else 0.5 * (lo + hi)[:2]
        corners = [np.array([x, y]) for x in (lo[0] + 0.3, hi[0] - 0.3) for y in (lo[1] + 0.3, hi[1] - 0.3)]
        cam_xy = corners[int(rng.integers(len(corners)))]
        pose = placement_pose(rng, placement, cam_xy, target)
        camera = cameras[str(rng.choice(list(cameras)))]
        frame = camera.render(scene, pose, rng, visibility=True)
        if not saw_something(frame, min_share=0.1):
            continue  # the corner held a shelf or a cupboard and the camera stood inside it: it saw nothing
        truths, dont = split_truth(camera, frame, min_visible)
        made += 1
        yield EvalSample(frame, truths, dont)


def fixed_camera_sequence(n_frames: int, seed: int = 6000, *, placement: str = "elevated", room: str | None = None,
                          n_people: int = 3, dt: float = 0.5, camera: tuple[float, float, float] | None = None,
                          n_torso_clutter: int = 0, min_visible: float = 0.3) -> list[EvalSample]:
    """A fixed camera's frames of an office or lab with desks, monitors and PC towers, and people walking through.

    The room is :func:`lsn.sim.rooms.make_scene`'s empty office or laboratory (``room``, default drawn)
    with :func:`add_desk_clutter`; ``n_people`` walk random free paths (:func:`lsn.sim.motion.random_walkers`),
    starting in the first 40 % of the sequence and staying at their last waypoint; one camera of
    ``placement`` (:data:`PLACEMENTS`; or ``camera`` = height m, pitch down deg, roll deg, fixed) in a room
    corner looking at the room's centre, a Kinect v1 or an Xtion (drawn once), ``dt`` s between frames.
    ``n_torso_clutter`` more person-sized things stand on free floor in front of the camera (:func:`torso_clutter`). The static clutter is the same in every frame: the
    case of :class:`lsn.background.StaticBackground`.
    """

    rng = np.random.default_rng(seed)
    kind = room or str(rng.choice(["office", "laboratory"]))
    base = make_scene(f"{kind}_empty", rng, ceiling=False)
    add_desk_clutter(base, rng, probability=1.0)
    lo, hi = np.asarray(base.bounds_min), np.asarray(base.bounds_max)
    corners = [np.array([x, y]) for x in (lo[0] + 0.3, hi[0] - 0.3) for y in (lo[1] + 0.3, hi[1] - 0.3)]
    cam_xy = corners[int(rng.integers(len(corners)))]
    pose = placement_pose(rng, placement, cam_xy, 0.5 * (lo + hi)[:2])
    if camera is not None:
        yaw = math.atan2(*(0.5 * (lo + hi)[:2] - cam_xy)[::-1])
        pose = robot_camera_pose(float(cam_xy[0]), float(cam_xy[1]), yaw, height=camera[0], tilt=math.radians(camera[1]))
        r = math.radians(camera[2])
        pose[:3, :3] = pose[:3, :3] @ np.array([[math.cos(r), -math.sin(r), 0.0], [math.sin(r), math.cos(r), 0.0], [0.0, 0.0, 1.0]])
    # the people walk in front of the camera: a 4 m square 3.3 m ahead of it, inside the room
    ahead = cam_xy + 3.3 * pose[:2, 2] / max(float(np.linalg.norm(pose[:2, 2])), 1e-9)
    view = Scene(kind=base.kind, objects=base.objects, bounds_min=np.append(np.maximum(lo[:2], ahead - 2.0), lo[2]),
                 bounds_max=np.append(np.minimum(hi[:2], ahead + 2.0), hi[2]))
    for _ in range(n_torso_clutter):
        xy = free_spot(rng, view, 0.5)
        if xy is not None:
            for o in torso_clutter(rng, xy):
                base.add(o)
    walkers: list = []
    for n_way in (4, 3, 2):
        try:
            walkers = random_walkers(rng, view, n_people, n_waypoints=n_way, start_range=(0.0, 0.4 * n_frames * dt),
                                     end="stay")
            break
        except InputError:
            continue
    track = PeopleTrack(walkers)
    name = str(rng.choice(list(SENSORS)))
    sensor = DepthCamera(dataclasses.replace(SENSORS[name], colors=False))
    out = []
    for k in range(n_frames):
        frame = sensor.render(track.scene_at(base, k * dt), pose, rng, visibility=True)
        truths, dont = split_truth(sensor, frame, min_visible)
        out.append(EvalSample(frame, truths, dont))
    return out


def sequence_rates(detector: SurfaceNormalDetector, frames: list[EvalSample], background=None,
                   radius: float = 0.5, floor: str = "known") -> dict[str, dict[str, float]]:
    """:func:`f1_rates` of ``detector`` over one fixed camera's ``frames`` in order.

    Returns ``"single"`` (each frame on its own) and, with ``background`` (a
    :class:`lsn.background.StaticBackground`, reset first), ``"background"``: the same detections
    passed through it frame by frame, as ``detect(..., background=)`` does (a live camera), and
    ``"background_lookahead"``: through a second model of its config shown the first ``min_frames`` frames
    first (:meth:`~lsn.rgbd.detector.SurfaceNormalDetector.prime_background`), as ``lsn detect rgbd DIR_OR_BAG``
    runs a recording; ``"*_settled"`` score only the frames from the model's ``min_frames`` on (no surface is
    static before without the look-ahead). ``floor="auto"``: the floor of one :class:`~lsn.rgbd.floor.FloorTracker` over the
    sequence, as ``lsn detect rgbd DIR_OR_BAG`` takes it (each rate then holds ``floor_failures`` and ``floor_wrong``).
    """
    look = None
    if background is not None:
        background.reset()
        look = detector.prime_background(type(background)(background.config), (s.frame.points for s in frames),
                                         **({"auto_floor": True} if floor == "auto" else {"pose": frames[0].frame.pose}))
    settle = background.config.min_frames if background is not None else 0
    keys = ("single", "background", "background_lookahead") if background is not None else ("single",)
    counts = {f"{k}{s}": [0, 0, 0, 0, 0, 0] for k in keys for s in ("", "_settled")}
    tracker = detector.floor_tracker() if floor == "auto" else None
    for n, sample in enumerate(frames):
        fr = sample.frame
        dets, pos, no_floor = detect_frame(detector, fr, floor, tracker)
        wrong = _floor_was_wrong(detector, fr, floor, no_floor)
        runs = {"single": (dets, pos)}
        if background is not None:
            pose = fr.pose if floor == "known" or no_floor else detector.last_pose_
            for key, model in (("background", background), ("background_lookahead", look)):
                kept = model(fr.points, pose, dets) if not no_floor else []
                keep = np.array([any(k is d for k in kept) for d in dets], dtype=bool)
                runs[key] = (kept, pos[keep])
        for key, (_, p) in runs.items():
            tp, fn, fp = _counts(p, sample, radius)
            for name in (key, f"{key}_settled") if n >= settle else (key,):
                c = counts[name]
                c[:] = [c[0] + tp, c[1] + fn, c[2] + fp, c[3] + 1, c[4] + no_floor, c[5] + wrong]
    out = {}
    for key, (tp, fn, fp, nf, failed, n_wrong) in counts.items():
        out[key] = f1_rates({"frames": nf, "people": tp + fn, "detected": tp, "detection_rate": tp / max(tp + fn, 1),
                             "false_positives": fp, "fp_per_frame": fp / max(nf, 1)})
        if floor != "known":
            out[key]["floor_failures"] = failed
            out[key]["floor_wrong"] = n_wrong
    return out


def sum_rates(parts: list[dict]) -> dict:
    """The rates of :func:`evaluate` over several parts (frames, people, detections and false positives added up;
    ``floor_failures`` and ``floor_wrong`` too where the parts hold them)."""
    keys = ("frames", "people", "detected", "false_positives") + tuple(
        k for k in ("floor_failures", "floor_wrong") if any(k in p for p in parts))
    tot = {k: sum(p.get(k, 0) for p in parts) for k in keys}
    return {**tot, "detection_rate": tot["detected"] / max(tot["people"], 1),
            "fp_per_frame": tot["false_positives"] / max(tot["frames"], 1)}


def f1_rates(res: dict[str, float]) -> dict[str, float]:
    """Precision, recall and F1 of :func:`evaluate`'s counts, added to a copy of ``res``."""
    tp, fn, fp = res["detected"], res["people"] - res["detected"], res["false_positives"]
    precision = tp / max(tp + fp, 1)
    recall = tp / max(tp + fn, 1)
    return {**res, "precision": precision, "recall": recall,
            "f1": 2 * precision * recall / max(precision + recall, 1e-12)}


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


__all__ = ["CATEGORIES", "EVAL_SENSORS", "PLACEMENTS", "SENSORS", "EvalSample", "add_desk_clutter", "evaluate", "f1_rates", "group_frames",
           "fixed_camera_sequence", "group_rates", "torso_clutter", "held_out_frames", "merge_rates", "placement_frames", "placement_pose", "score",
           "sequence_rates", "side_by_side_frames", "split_truth"]
