"""People tracking studies: CLEAR-MOT of the three detectors' tracks, in simulation and on the annotated benchmark bag.

Simulated sequences (:func:`simulate_sequence`): one furnished, otherwise empty room of
:mod:`lsn.sim.rooms` with 1-8 people who

* ``walking`` -- walk long random free paths through the room the whole time;
* ``crossing`` -- enter on one side of the room and leave on another, some side by side
  (:func:`lsn.sim.motion.crossing_walkers`), at random times;
* ``standing`` -- appear at random times, walk a few metres and stand still for the rest
  of the sequence;

and, in every sequence, two static person-like objects in view for the whole time: a coat
stand (a 5 cm pole) and a chair's four legs, plus random leg-height clutter. The sensors:

* ``laser`` -- the leg_tracker scanner (768 beams, 270 deg) on a robot standing by a wall
  (people count up to 5 m from it, the reach of the leg detector's training data);
* ``rgbd`` -- a fixed Kinect v1 at 1.1 m by the same wall, looking into the room;
* ``voxel`` -- four Kinect v2 under the ceiling (the voxel paper's rig).

A person counts in a frame when the sensor sees them (laser: at least 3 beams on them;
depth sensors: at least 30 % of the body in sight, 0.7-4.8 m from the RGB-D camera); a
track near a person who is there but not seen (hidden, out of view) is neither a hit nor a
false positive. Scores: per-frame people precision and recall of the detector's own output
and of the confirmed tracks (0.75 m, Hungarian), CLEAR-MOT and HOTA at 0.75 m
(:mod:`lsn.eval.mot`), identity switches per person-minute, and the confirmed tracks that
stayed on a static object (all their life within 0.75 m of it, and on no person most of
that time).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lsn.config import field
from lsn.data import data_path
from lsn.errors import InputError
from lsn.eval.matching import match_positions
from lsn.eval.mot import MotFrame, clear_mot, distractor_matched, hota
from lsn.geometry import invert_pose, transform_points
from lsn.io.bag import read_scans, read_scans_with_tracks
from lsn.laser.data import (
    LEG_TRACKER_DIR,
    NEGATIVE_BAGS,
    NEGATIVE_TOPICS,
    POSITIVE_BAGS,
    people_of_legs,
    read_labelled_scans,
)
from lsn.laser.detector import LaserLegDetector
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.sim.camera import KINECT_V1, KINECT_V2, DepthCamera, DepthSensorRig, robot_camera_pose
from lsn.sim.furniture import footprint, footprint_overlaps
from lsn.sim.geometry import cylinder
from lsn.sim.laser import SCANNER_PRESETS, Laser2D
from lsn.sim.motion import PeopleTrack, Walker, crossing_walkers, free_floor_obstacles, random_walkers
from lsn.sim.multi import ceiling_sensor_poses
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import make_scene
from lsn.sim.scene import ObjectClass, SceneObject
from lsn.studies.laser_sim import add_leg_height_clutter
from lsn.tracking.people import (
    Measurements,
    PeopleTracking,
    PeopleTrackingConfig,
    laser_measurements,
    points_measurements,
)
from lsn.tracking.recording import blank_cloud, floor_points, laser_tracking_detector, track_laser_scans
from lsn.tracking.tracker import Track
from lsn.voxel.detector import VoxelCnnDetector

__all__ = [
    "SCENARIOS",
    "SENSORS",
    "SequenceTruth",
    "TrackingStudyConfig",
    "benchmark_bag",
    "detectors",
    "evaluate",
    "negative_bag",
    "positive_bags",
    "run_sequence",
    "simulate_sequence",
    "summarise",
    "truth_ids",
]

log = logging.getLogger(__name__)

SCENARIOS = ("walking", "crossing", "standing")
SENSORS = ("laser", "rgbd", "voxel")
MATCH = 0.75  # m, the leg_tracker benchmarks' CLEAR-MOT threshold


@dataclass(frozen=True)
class TrackingStudyConfig:
    """One run of the simulated tracking study."""

    sensors: tuple[str, ...] = field(SENSORS, description="which sensors to simulate")
    scenarios: tuple[str, ...] = field(SCENARIOS, description="how the people move")
    n_people: tuple[int, ...] = field((1, 2, 4, 8), description="people per sequence (one sequence per count)")
    laser_seconds: float = field(30.0, description="length of a laser sequence (s)")
    rgbd_seconds: float = field(12.0, description="length of an RGB-D sequence (s)")
    voxel_seconds: float = field(10.0, description="length of a voxel-rig sequence (s)")
    frame_rate: float = field(10.0, description="frames per second (laser and RGB-D)")
    voxel_frame_rate: float = field(5.0, description="frames per second of the voxel rig")
    room_size: tuple[float, float] = field((7.0, 6.0), description="room size (m); the sensors stand by its west wall")
    laser_scanner: str = field("leg_tracker", description="the simulated laser's scanner preset "
                               "(lsn.sim.laser.SCANNER_PRESETS: beams, field of view, noise, mounting height)")
    laser_range: float = field(5.0, description="people farther from the scanner do not count (the leg detector's "
                               "training data reach 5 m)")
    voxel_sensors: int = field(4, description="ceiling Kinect v2 sensors of the voxel rig")
    clutter_per_m2: float = field(0.05, description="random leg-height clutter items per m^2 (besides the coat stand "
                                  "and the chair)")
    seed: int = field(0, description="seed of rooms, paths and sensor noise")
    walker_clearance: float | None = field(0.6, description="walkers give way to each other, keeping this far (m, "
                                           "centre to centre) apart (lsn.sim.motion.PeopleTrack.clearance); None: "
                                           "they walk through each other")
    tracking: PeopleTrackingConfig | None = field(None, description="the tracker; None: each sensor's default "
                                                  "(PeopleTrackingConfig.for_sensor)")

    def __post_init__(self) -> None:
        bad = [s for s in self.sensors if s not in SENSORS] + [s for s in self.scenarios if s not in SCENARIOS]
        if bad:
            raise InputError(f"TrackingStudyConfig: unknown sensors or scenarios {bad}")
        if self.laser_scanner not in SCANNER_PRESETS:
            raise InputError(f"TrackingStudyConfig.laser_scanner: unknown preset {self.laser_scanner!r} (one of "
                             f"{sorted(SCANNER_PRESETS)})")
        if any(n < 1 or n > 12 for n in self.n_people):
            raise InputError(f"TrackingStudyConfig.n_people must lie in 1..12, got {self.n_people}")
        if not (self.frame_rate > 0 and self.voxel_frame_rate > 0):
            raise InputError("TrackingStudyConfig: frame rates must be > 0")

    def seconds(self, sensor: str) -> float:
        return {"laser": self.laser_seconds, "rgbd": self.rgbd_seconds, "voxel": self.voxel_seconds}[sensor]

    def rate(self, sensor: str) -> float:
        return self.voxel_frame_rate if sensor == "voxel" else self.frame_rate

    def tracking_for(self, sensor: str) -> PeopleTrackingConfig:
        """The tracking config of ``sensor``: ``tracking``, or that sensor's default."""
        return self.tracking if self.tracking is not None else PeopleTrackingConfig.for_sensor(sensor)


@dataclass
class SequenceTruth:
    """A simulated sequence: the frames and, per frame, who counts.

    Attributes
    ----------
    name : str
    sensor : str
    stamps : list of float
    frames : list
        The sensor frames (LaserFrame, RGBDFrame or MultiDepthFrame of :mod:`lsn.sim.frames`).
    truth_ids, truth_xy : list of ndarray
        The people who count, per frame: ids (k,) and floor positions (k, 2) in the tracker's frame.
    dont_care_xy : list of ndarray
        People there but not seen, per frame (m, 2).
    static_xy : ndarray of shape (s, 2)
        The static person-like objects, in the tracker's frame.
    """

    name: str
    sensor: str
    stamps: list[float]
    frames: list[Any]
    truth_ids: list[np.ndarray]
    truth_xy: list[np.ndarray]
    dont_care_xy: list[np.ndarray]
    static_xy: np.ndarray


# ----------------------------------------------------------------------------- worlds


def _static_objects(base: Any, sensor_xy: np.ndarray) -> np.ndarray:
    """A coat stand and a chair's four legs in front of the sensor (added to ``base``); their floor positions."""

    stand = sensor_xy + [2.5, 1.0]
    chair = sensor_xy + [3.2, -1.2]
    base.add(SceneObject("coat_stand", ObjectClass.COAT_STAND,
                         cylinder(np.r_[stand, 0.0], np.r_[stand, 1.7], 0.025, segments=12)))
    for j, (du, dv) in enumerate(((-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2))):
        p = chair + [du, dv]
        base.add(SceneObject(f"chair_leg_{j}", ObjectClass.CHAIR, cylinder(np.r_[p, 0.0], np.r_[p, 0.45], 0.015, 8)))
    return np.array([stand, chair])


def _clear_floor(base: Any, keep_clear: Sequence[np.ndarray], clearance: float) -> int:
    """Remove from ``base`` (in place) every furniture unit whose floor footprint comes within ``clearance`` m of a
    polyline of ``keep_clear`` (each (k, 2); k = 1: a point); walls, doors, floor and ceiling stay. Returns the units
    removed.

    A unit is the objects sharing a name before its first ``/`` (a desk with its monitor and chair).
    """

    fixed = (ObjectClass.FLOOR, ObjectClass.CEILING, ObjectClass.WALL, ObjectClass.DOOR_FRAME, ObjectClass.PERSON)
    units: dict[str, list[Any]] = {}
    for o in base.objects:
        if o.cls not in fixed and len(o.mesh.vertices):
            units.setdefault(o.name.split("/")[0], []).append(o)
    points = []
    for line in keep_clear:
        line = np.asarray(line, dtype=np.float64).reshape(-1, 2)
        points.append(line[:1])
        for a, b in zip(line[:-1], line[1:]):
            n = max(2, int(np.ceil(np.linalg.norm(b - a) / 0.1)) + 1)
            points.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    pts = np.concatenate(points) if points else np.zeros((0, 2))
    gone = set()
    for name, objs in units.items():
        low = [o for o in objs if o.mesh.vertices[:, 2].min() < 1.0]  # what stands on the floor
        if low:
            lo, hi = footprint(low)
            if any(footprint_overlaps(q, q, [(lo, hi)], clearance) for q in pts):
                gone.add(name)
    base.objects = [o for o in base.objects if o.name.split("/")[0] not in gone or o.cls in fixed]
    return len(gone)


def _crossing(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray, n_people: int, seconds: float,
              avoid: np.ndarray, clearance: float) -> list[Any]:
    """``n_people`` crossing walkers whose straight paths keep ``clearance`` m from the points ``avoid`` (k, 2)."""

    out: list[Any] = []
    for _ in range(50):
        for w in crossing_walkers(rng, lo + 1.5, hi - 1.5, n_people - len(out),
                                  time_range=(0.0, max(0.0, seconds - 8.0)), first_id=len(out)):
            pts = np.concatenate([a + np.linspace(0, 1, 30)[:, None] * (b - a)
                                  for a, b in zip(w.waypoints[:-1], w.waypoints[1:])])
            if np.min(np.linalg.norm(pts[:, None, :] - avoid[None], axis=2)) >= clearance:
                out.append(Walker(len(out), w.shape, w.waypoints, w.speed, w.pose, w.start_time, w.end, w.phase0))
        if len(out) == n_people:
            return out
    raise InputError(f"no crossing paths clear of the static objects for {n_people} walkers")


def _world(scenario: str, n_people: int, seconds: float, cfg: TrackingStudyConfig, rng: np.random.Generator
           ) -> tuple[Callable[[float], Any], np.ndarray, np.ndarray, Any]:
    """(world(t), sensor floor xy, static objects xy, base scene) of one sequence.

    The sensor stands by the middle of the west wall and the static objects in front of it, the furniture
    cleared from their spots and from the lines of sight between them (a robot stands on free floor, the
    objects are in view); crossing people walk over floor cleared for them, and keep clear of the static
    objects, as the walkers of the other scenarios do of all furniture.
    """

    base = make_scene("laboratory_empty", rng, size=tuple(cfg.room_size))
    lo, hi = np.asarray(base.bounds_min[:2], float), np.asarray(base.bounds_max[:2], float)
    sensor = np.array([lo[0] + 0.4, 0.5 * (lo[1] + hi[1])])
    spots = sensor + np.array([[2.5, 1.0], [3.2, -1.2]])  # the coat stand, the chair
    _clear_floor(base, [sensor[None, :], *[np.stack([sensor, q]) for q in spots]], 0.5)
    if scenario == "crossing":
        walkers = _crossing(rng, lo, hi, n_people, seconds, spots, 0.6)
        _clear_floor(base, [w.waypoints for w in walkers], 0.4)
    static_xy = _static_objects(base, sensor)
    if scenario != "crossing":
        walking = scenario == "walking"
        for n_waypoints in ((12, 9, 6, 4, 3) if walking else (3, 2)):  # furniture may leave no long free path
            try:
                walkers = random_walkers(rng, base, n_people, n_waypoints=n_waypoints, end="stay",
                                         start_range=(0.0, 0.0) if walking else (0.0, seconds / 2))
                break
            except InputError:
                continue
        else:
            raise InputError(f"no free paths for {n_people} walkers in the room")
    keep = [w.waypoints for w in walkers] + [sensor[None, :], static_xy]
    add_leg_height_clutter(base, rng, cfg.clutter_per_m2, keep, clearance=0.45)
    track = PeopleTrack(walkers, clearance=cfg.walker_clearance, obstacles=free_floor_obstacles(base))
    return (lambda t: track.scene_at(base, t)), sensor, static_xy, base


def simulate_sequence(sensor: str, scenario: str, n_people: int, cfg: TrackingStudyConfig, seed: int,
                      on_frame: Callable[[Any], Any] | None = None) -> SequenceTruth:
    """Render one simulated sequence with its truth (see the module docstring).

    ``on_frame`` is called on each rendered frame as it comes (LaserFrame, RGBDFrame or
    MultiDepthFrame of :mod:`lsn.sim.frames`) and what it returns is kept in ``frames``
    (default: the frame itself), so a long depth sequence need not be held in memory.
    """

    keep = on_frame if on_frame is not None else (lambda f: f)
    rng = np.random.default_rng(seed)
    n_rng = rng.spawn(1)[0]
    seconds, rate = cfg.seconds(sensor), cfg.rate(sensor)
    for attempt in range(5):  # a crowded room may hold no free paths: draw another room
        try:
            world, sensor_xy, static_xy, base = _world(scenario, n_people, seconds, cfg, rng.spawn(1)[0])
            break
        except InputError:
            if attempt == 4:
                raise
    stamps = list(np.arange(int(round(seconds * rate))) / rate)
    frames, ids, xys, dont = [], [], [], []
    if sensor == "laser":

        laser = Laser2D(SCANNER_PRESETS[cfg.laser_scanner])
        pose = laser.pose_at(float(sensor_xy[0]), float(sensor_xy[1]), 0.0)
        inv = invert_pose(pose)
        for t in stamps:
            f = laser.render(RayCaster(world(t)), pose, n_rng, stamp=t, visibility=False)
            seen = [int(np.sum(f.person_id == p.person_id)) >= 3
                    and np.linalg.norm(p.position[:2] - sensor_xy) <= cfg.laser_range for p in f.people]
            frames.append(keep(f))
            ids.append(np.array([p.person_id for p, o in zip(f.people, seen) if o], dtype=np.int64))
            xys.append(_to(inv, [p.position for p, o in zip(f.people, seen) if o]))
            dont.append(_to(inv, [p.position for p, o in zip(f.people, seen) if not o]))
        return SequenceTruth(f"laser_{scenario}_{n_people}", sensor, stamps, frames, ids, xys, dont,
                             _to(inv, list(static_xy)))
    if sensor == "rgbd":

        camera = DepthCamera(KINECT_V1)
        pose = robot_camera_pose(float(sensor_xy[0]), float(sensor_xy[1]), 0.0, 1.1, math.radians(10.0))
        for t in stamps:
            f = camera.render(RayCaster(world(t)), pose, n_rng, stamp=t)
            seen = [camera.in_sight_fraction(f, p) >= 0.3 and 0.7 <= np.linalg.norm(p.position[:2] - sensor_xy) <= 4.8
                    for p in f.people]
            _truth_rows(f.people, seen, ids, xys, dont)
            frames.append(keep(f))
        return SequenceTruth(f"rgbd_{scenario}_{n_people}", sensor, stamps, frames, ids, xys, dont, static_xy)

    rig = DepthSensorRig(ceiling_sensor_poses(base.bounds_min, base.bounds_max, cfg.voxel_sensors), KINECT_V2)
    for t in stamps:
        f = rig.render(RayCaster(world(t)), n_rng, stamp=t)
        vis = f.visible_fraction
        _truth_rows(f.people, [vis.get(p.person_id, 0.0) >= 0.3 for p in f.people], ids, xys, dont)
        frames.append(keep(f))
    return SequenceTruth(f"voxel_{scenario}_{n_people}", sensor, stamps, frames, ids, xys, dont, static_xy)


def _truth_rows(people: Sequence[Any], seen: Sequence[bool], ids: list, xys: list, dont: list) -> None:
    """Append one frame's counted people (ids, floor xy) and the ones there but not seen (floor frame)."""
    ids.append(np.array([p.person_id for p, o in zip(people, seen) if o], dtype=np.int64))
    xys.append(np.array([p.position[:2] for p, o in zip(people, seen) if o]).reshape(-1, 2))
    dont.append(np.array([p.position[:2] for p, o in zip(people, seen) if not o]).reshape(-1, 2))


def _to(inv: np.ndarray, positions: Sequence[np.ndarray]) -> np.ndarray:
    """World floor positions (x, y[, z]) -> the sensor's floor plane (x, y), shape (k, 2)."""
    p = np.asarray([np.r_[q[:2], 0.0] for q in positions], dtype=np.float64).reshape(-1, 3)
    return transform_points(p, inv)[:, :2]


# ----------------------------------------------------------------------------- detection and tracking


@dataclass(frozen=True)
class DetectedFrame:
    """One frame of a sequence as the study keeps it.

    Attributes
    ----------
    shipped_xy : ndarray of shape (k, 2)
        People found by the detector as shipped (its own threshold), tracker frame.
    measurements : Measurements
        What the tracker reads (sensor frame = tracker frame here: the sensors do not move).
    """

    shipped_xy: np.ndarray
    measurements: Measurements


def detectors(sensor: str) -> tuple[Any, Any]:
    """(the detector as shipped, the detector the tracker reads) for ``sensor``."""
    if sensor == "laser":

        base = LaserLegDetector.default()
        return base, laser_tracking_detector(base)
    if sensor == "rgbd":

        det = SurfaceNormalDetector.default()
        return det, det

    det = VoxelCnnDetector.default()
    return det, det


def laser_frames(scans: Sequence[Any], dets: tuple[Any, Any], tracking: PeopleTrackingConfig) -> list[DetectedFrame]:
    """The :class:`DetectedFrame` of each scan: the shipped detector's people and the tracker's legs."""
    shipped, reader = dets
    plain = shipped.detect_batch(scans)
    low = plain if reader is shipped else reader.detect_batch(scans)
    return [DetectedFrame(np.asarray(d0.people.positions, dtype=np.float64).reshape(-1, 2),
                          laser_measurements(d, s, tracking.lone_leg_noise, tracking.tracker.measurement_noise))
            for s, d0, d in zip(scans, plain, low)]


def depth_frame(frame: Any, sensor: str, det: Any, tracking: PeopleTrackingConfig) -> DetectedFrame:
    """The :class:`DetectedFrame` of one simulated RGB-D or voxel-rig frame (floor frame)."""
    if sensor == "rgbd":
        dets = [] if blank_cloud(frame.points) else det.detect(frame.points, pose=frame.pose)
        xy = np.array([d.floor_position[:2] for d in dets]).reshape(-1, 2)
        pts = floor_points(frame.points, frame.pose, tracking.point_stride)
    else:
        analysis = det.analyse(frame.points, frame.poses)
        dets = analysis.detections
        xy = np.array([d.position[:2] for d in dets]).reshape(-1, 2)
        pts = analysis.cloud.points()[0]
    m = points_measurements(xy, np.array([d.score for d in dets]), pts, tracking.min_height, tracking.max_height,
                            np.array([d.height for d in dets]))
    return DetectedFrame(xy, m)


def detect_sequence(sensor: str, scenario: str, n_people: int, cfg: TrackingStudyConfig, seed: int,
                    dets: tuple[Any, Any] | None = None) -> tuple[SequenceTruth, float]:
    """Simulate a sequence and keep, per frame, only its :class:`DetectedFrame`; returns it and the detection seconds."""
    dets = dets if dets is not None else detectors(sensor)
    if sensor == "laser":
        seq = simulate_sequence(sensor, scenario, n_people, cfg, seed, on_frame=lambda f: f.scan)
        t0 = time.perf_counter()
        seq.frames = laser_frames(seq.frames, dets, cfg.tracking_for(sensor))
        return seq, time.perf_counter() - t0
    spent = [0.0]

    def on_frame(f: Any) -> DetectedFrame:
        t0 = time.perf_counter()
        out = depth_frame(f, sensor, dets[0], cfg.tracking_for(sensor))
        spent[0] += time.perf_counter() - t0
        return out

    seq = simulate_sequence(sensor, scenario, n_people, cfg, seed, on_frame=on_frame)
    return seq, spent[0]


def run_sequence(seq: SequenceTruth, tracking: PeopleTrackingConfig) -> dict[str, Any]:
    """Track through a :func:`detect_sequence` sequence; returns the shipped detections and tracks per frame, and
    the tracker's time."""
    tracker = PeopleTracking(tracking)
    tracks_out = []
    t0 = time.perf_counter()
    for stamp, f in zip(seq.stamps, seq.frames):
        tracks_out.append(tracker.step(f.measurements, stamp))
    return {"detections": [f.shipped_xy for f in seq.frames], "tracks": tracks_out,
            "track_seconds": time.perf_counter() - t0}


def _without_dont_care(xy: np.ndarray, truth: np.ndarray, dont: np.ndarray) -> np.ndarray:
    """Indices of the positions not on a person who is there but not seen: one whose nearest person, counted or
    not, is such a person within 0.75 m (:func:`lsn.eval.mot.distractor_matched`)."""
    return np.flatnonzero(~distractor_matched(xy, truth, dont, MATCH))


def evaluate(seq: SequenceTruth, run: dict[str, Any], detect_seconds: float = float("nan")) -> dict[str, Any]:
    """Scores of one tracked sequence (see the module docstring); ``detect_seconds``: the detectors' time."""
    before = {"tp": 0, "fp": 0, "fn": 0}
    after = {"tp": 0, "fp": 0, "fn": 0}
    frames = []
    track_positions: dict[int, list[np.ndarray]] = {}
    on_person: dict[int, int] = {}  # frames in which a track was on a person (counted, or there but not seen)
    for k in range(len(seq.stamps)):
        gt, gid, dc = seq.truth_xy[k], seq.truth_ids[k], seq.dont_care_xy[k]
        det = run["detections"][k]
        det = det[_without_dont_care(det, gt, dc)]
        m = match_positions(det, gt, MATCH)
        before["tp"] += m.n_true_positives
        before["fp"] += m.n_false_positives
        before["fn"] += m.n_false_negatives
        tracks: list[Track] = run["tracks"][k]
        txy = np.array([t.position for t in tracks]).reshape(-1, 2)
        tid = np.array([t.id for t in tracks], dtype=np.int64)
        for t in tracks:
            track_positions.setdefault(t.id, []).append(t.position)
        keep = _without_dont_care(txy, gt, dc)
        for i in np.setdiff1d(np.arange(len(tid)), keep):
            on_person[int(tid[i])] = on_person.get(int(tid[i]), 0) + 1
        txy, tid = txy[keep], tid[keep]
        m = match_positions(txy, gt, MATCH)
        for i in m.pairs[:, 0]:
            on_person[int(tid[i])] = on_person.get(int(tid[i]), 0) + 1
        after["tp"] += m.n_true_positives
        after["fp"] += m.n_false_positives
        after["fn"] += m.n_false_negatives
        frames.append(MotFrame.of(gid, gt, tid, txy))
    mot = clear_mot(frames, MATCH)
    h = hota(frames, MATCH)
    rate = 1.0 / np.median(np.diff(seq.stamps)) if len(seq.stamps) > 1 else 1.0
    person_minutes = sum(len(g) for g in seq.truth_ids) / rate / 60.0
    static_tracks = 0
    for t_id, pos in track_positions.items():
        # a track that stayed near a static object all its life, and was not on a person most of that time (a
        # person's short track as they walk past the coat stand is not one)
        p = np.asarray(pos)
        if (len(seq.static_xy) and 2 * on_person.get(t_id, 0) < len(p)
                and np.min(np.max(np.linalg.norm(p[:, None, :] - seq.static_xy[None], axis=2), axis=0)) < MATCH):
            static_tracks += 1
    n = len(seq.stamps)

    def pr(c: dict[str, int]) -> tuple[float, float]:
        return (c["tp"] / (c["tp"] + c["fp"]) if c["tp"] + c["fp"] else float("nan"),
                c["tp"] / (c["tp"] + c["fn"]) if c["tp"] + c["fn"] else float("nan"))

    p0, r0 = pr(before)
    p1, r1 = pr(after)
    return {
        "sequence": seq.name, "sensor": seq.sensor, "frames": n, "truths": mot["truths"], "person_minutes": person_minutes,
        "precision_detector": p0, "recall_detector": r0, "precision_tracks": p1, "recall_tracks": r1,
        "mota": mot["mota"], "motp": mot["motp"], "id_switches": mot["id_switches"],
        "false_positives": mot["false_positives"], "misses": mot["misses"], "idf1": mot["idf1"],
        "hota": h["hota"], "deta": h["deta"], "assa": h["assa"],
        "switches_per_person_minute": mot["id_switches"] / person_minutes if person_minutes else float("nan"),
        "tracks_on_static_objects": static_tracks, "track_ids": len(track_positions),
        "track_ms_per_frame": 1e3 * run["track_seconds"] / max(n, 1),
        "detect_ms_per_frame": 1e3 * detect_seconds / max(n, 1),
    }


def summarise(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Pooled scores of the rows of one sensor: MOTA over all truths, switches per person-minute, and the rest."""
    truths = sum(r["truths"] for r in rows)
    errors = sum(r["misses"] + r["false_positives"] + r["id_switches"] for r in rows)
    pm = sum(r["person_minutes"] for r in rows)
    sw = sum(r["id_switches"] for r in rows)
    return {
        "sequences": len(rows), "truths": truths, "person_minutes": pm,
        "mota": 1.0 - errors / truths if truths else float("nan"),
        "id_switches": sw, "switches_per_person_minute": sw / pm if pm else float("nan"),
        "false_positives": sum(r["false_positives"] for r in rows), "misses": sum(r["misses"] for r in rows),
        "tracks_on_static_objects": sum(r["tracks_on_static_objects"] for r in rows),
        "min_sequence_mota": min(r["mota"] for r in rows),
        "mean_hota": float(np.mean([r["hota"] for r in rows])),
        "track_ms_per_frame": float(np.mean([r["track_ms_per_frame"] for r in rows])),
    }


# ----------------------------------------------------------------------------- the benchmark bag

BENCH_BAG = ("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")


def benchmark_bag(configs: dict[str, PeopleTrackingConfig], max_scans: int | None = None) -> list[dict[str, Any]]:
    """Tracks on ``person_following_outdoor_1``: per config, per-frame people precision / recall and CLEAR-MOT.

    Only the followed person (id 2) is annotated, so scores count in the annotated scans (6,179 of
    the 7,170; a track on another real passer-by there is a false positive), as ``laser_people`` does;
    "all scans" adds the unannotated scans' tracks as false positives. The message written after
    scan k belongs to scan k (:func:`lsn.io.bag.read_scans_with_tracks`). The bag has no odometry
    (its topics: the scan, the ground truth, markers), so the tracker's frame is the laser's.
    """

    pairs = read_scans_with_tracks(data_path(*BENCH_BAG), "/scan_base2", "/ground_truth_people_tracks")
    if max_scans is not None:
        pairs = pairs[:max_scans]
    scans = [s for s, _ in pairs]
    shipped, reader = detectors("laser")
    t0 = time.perf_counter()
    low = reader.detect_batch(scans)
    plain = shipped.detect_batch(scans)
    t_det = time.perf_counter() - t0
    rows = []
    for name, cfg in [("detector alone", None), *configs.items()]:
        frames_ann, frames_all = [], []
        t_track = 0.0
        tracking = PeopleTracking(cfg) if cfg is not None else None
        fresh = -1
        for (scan, gt), d, d0 in zip(pairs, low, plain):
            gx = np.array([p for _, p in gt]).reshape(-1, 2)
            gi = np.array([i for i, _ in gt], dtype=np.int64)
            if tracking is None:
                # the detector has no identities: a detection takes the id of the truth it matches (so no
                # switches, and MOTA is the detection-only MODA), any other a new one
                xy = np.asarray(d0.people.positions).reshape(-1, 2)
                ids = np.arange(fresh, fresh - len(xy), -1, dtype=np.int64)
                fresh -= len(xy)
                m = match_positions(xy, gx, MATCH)
                ids[m.pairs[:, 0]] = gi[m.pairs[:, 1]]
            else:
                t1 = time.perf_counter()
                tracks = tracking.step_laser(d, scan)
                t_track += time.perf_counter() - t1
                xy = np.array([t.position for t in tracks]).reshape(-1, 2)
                ids = np.array([t.id for t in tracks], dtype=np.int64)
            f = MotFrame.of(gi, gx, ids, xy)
            frames_all.append(f)
            if len(gt):
                frames_ann.append(f)
        for span, frames in (("annotated scans", frames_ann), ("all scans", frames_all)):
            mot = clear_mot(frames, MATCH)
            row = {"tracker": name, "scored_in": span, "scans": len(frames),
                   "mota": mot["mota"], "motp": mot["motp"], "id_switches": mot["id_switches"],
                   "false_positives": mot["false_positives"], "misses": mot["misses"], "idf1": mot["idf1"],
                   "precision": mot["precision"], "recall": mot["recall"]}
            if span == "annotated scans":
                row["hota"] = hota(frames, MATCH)["hota"]
            else:
                row["hota"] = float("nan")
            row["track_ms_per_scan"] = 1e3 * t_track / len(pairs) if tracking is not None else float("nan")
            row["detect_ms_per_scan"] = 1e3 * t_det / len(pairs) / 2
            rows.append(row)
        log.info("%s: %s", name, {k: rows[-2][k] for k in ("mota", "precision", "recall", "id_switches")})
    return rows


# ----------------------------------------------------------------------------- the positive leg_tracker bags


def truth_ids(people: Sequence[np.ndarray], radius: float = 1.0) -> list[np.ndarray]:
    """Ids for labelled people without ids (one (k, 2) array a scan): a person takes the id of the one of the
    scan before within ``radius`` m (Hungarian on the distance), anybody else a new id (0, 1, ...)."""
    out: list[np.ndarray] = []
    prev, prev_ids, next_id = np.zeros((0, 2)), np.zeros(0, dtype=np.int64), 0
    for xy in people:
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        ids = np.full(len(xy), -1, dtype=np.int64)
        m = match_positions(xy, prev, radius)
        if len(m.pairs):
            ids[m.pairs[:, 0]] = prev_ids[m.pairs[:, 1]]
        new = ids < 0
        ids[new] = np.arange(next_id, next_id + int(new.sum()))
        next_id += int(new.sum())
        out.append(ids)
        prev, prev_ids = xy, ids
    return out


def positive_bags(runs: dict[str, tuple[Any, PeopleTrackingConfig]], bags: Sequence[str] = POSITIVE_BAGS
                  ) -> list[dict[str, Any]]:
    """Tracks on leg_tracker's positive bags (``/training_scan``, the legs of the walkers on
    ``/leg_cluster_positions``, a still scanner): CLEAR-MOT at 0.75 m per bag and pooled, per run.

    ``runs`` maps a name to (the detector the tracker reads, the tracking config). The people of a scan
    are its labelled legs paired (:func:`lsn.laser.data.people_of_legs`: closest legs within 0.6 m are
    one person, a leg left over is a person; positive_3 and a few scans of positive_1 hold two walkers),
    their ids carried from scan to scan by :func:`truth_ids`. The shipped laser model was trained on
    these bags, so the detector's part is optimistic; the comparison is of the trackers. Anybody not
    labelled whom the tracks hold counts as a false positive.
    """
    data = []
    for b in bags:
        pairs = read_labelled_scans(data_path(*LEG_TRACKER_DIR, b), "/training_scan", "/leg_cluster_positions")
        people = [people_of_legs(legs) for _, legs in pairs]
        data.append((b, [s for s, _ in pairs], people, truth_ids(people)))
    rows = []
    for name, (detector, cfg) in runs.items():
        per = []
        for bag, scans, people, ids in data:
            frames = [MotFrame.of(gid, truth, np.array([t.id for t in f.tracks], dtype=np.int64),
                                  np.array([t.position for t in f.tracks]).reshape(-1, 2))
                      for truth, gid, f in zip(people, ids, track_laser_scans(scans, detector, config=cfg))]
            mot = clear_mot(frames, MATCH)
            per.append(mot)
            rows.append({"tracker": name, "bag": bag, "scans": len(scans), **{k: mot[k] for k in (
                "truths", "mota", "precision", "recall", "id_switches", "false_positives", "misses")}})
        truths = sum(m["truths"] for m in per)
        errors = sum(m["false_positives"] + m["misses"] + m["id_switches"] for m in per)
        tp = truths - sum(m["misses"] for m in per)
        fp = sum(m["false_positives"] for m in per)
        rows.append({"tracker": name, "bag": "all", "scans": sum(len(d[1]) for d in data), "truths": truths,
                     "mota": 1.0 - errors / truths if truths else float("nan"),
                     "precision": tp / (tp + fp) if tp + fp else float("nan"),
                     "recall": tp / truths if truths else float("nan"),
                     "id_switches": sum(m["id_switches"] for m in per), "false_positives": fp,
                     "misses": sum(m["misses"] for m in per)})
    return rows


# ----------------------------------------------------------------------------- the people-free leg_tracker bag


def negative_bag(runs: dict[str, tuple[Any, PeopleTrackingConfig]], topics: Sequence[str] = NEGATIVE_TOPICS,
                 max_scans: int | None = None) -> list[dict[str, Any]]:
    """False tracks on leg_tracker's people-free ``negative_2.bag`` (three scanners of a robot driving through
    a lab, no odometry): per run and topic, the confirmed tracks reported a scan (every one is false) and the
    tracks born in all (distinct ids); ``runs`` as for :func:`positive_bags`.

    Real clutter gives the detector's weak people far more often than the simulated rooms do (person score
    0.3-0.5: 0.14-0.33 a scan here), so a tracker rule that leans on weak evidence is judged here too. The
    shipped laser model was trained on the ``/left_scan`` and ``/right_scan`` topics; ``/rear_scan`` is held out.
    """
    path = data_path(*LEG_TRACKER_DIR, NEGATIVE_BAGS[0])
    data = [(t, read_scans(path, t)[:max_scans]) for t in topics]
    detected: dict[tuple[int, str], list[Any]] = {}  # runs that share a detector detect each topic once
    rows = []
    for name, (detector, cfg) in runs.items():
        for topic, scans in data:
            tracking = PeopleTracking(cfg)
            reported, ids = 0, set()
            key = (id(detector), topic)
            if key not in detected:
                detected[key] = detector.detect_batch(scans)
            for scan, det in zip(scans, detected[key]):
                tracks = tracking.step_laser(det, scan)
                reported += len(tracks)
                ids.update(t.id for t in tracks)
            rows.append({"tracker": name, "topic": topic, "scans": len(scans),
                         "false_tracks_per_scan": reported / len(scans) if scans else float("nan"),
                         "false_track_ids": len(ids)})
    return rows
