"""Tracking people through a whole recording: a laser bag, a folder or bag of RGB-D clouds, a voxel-rig sequence.

Each function yields, frame by frame, what a command or a study needs to print, draw or
score: the frame's stamp and frame id, the detections and the confirmed tracks.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.geometry import transform_points
from lsn.io.bag import iter_pointclouds, iter_scans, list_topics
from lsn.io.cloud import read_cloud
from lsn.io.tf import read_transforms
from lsn.rgbd.detector import MIN_POINTS
from lsn.tracking.people import PeopleTracking, PeopleTrackingConfig
from lsn.tracking.tracker import Track

__all__ = ["LASER_LEG_THRESHOLD", "LASER_PERSON_SCORE", "TrackedFrame", "blank_cloud", "floor_points",
           "laser_tracking_config", "laser_tracking_detector", "track_laser_bag", "track_laser_scans", "track_rgbd_clouds", "track_voxel_sequence"]

log = logging.getLogger(__name__)

LASER_LEG_THRESHOLD = 0.2
"""Leg score at which a laser cluster is a leg for the tracker's detector (:func:`laser_tracking_detector`): it
decides the people of a model that pairs legs by rule; a model with a person model (the shipped one) makes its
person hypotheses from the clusters reaching ``PairingConfig.candidate_score`` whatever this is, and this only
decides which legs a detection lists."""

LASER_PERSON_SCORE = 0.1
"""Person score at which a laser person is handed to the tracker: far weaker than the detector's own 0.5. The
tracker starts and confirms tracks only with people scoring ``TrackerConfig.birth_score``; the weaker ones -- a
person seen by one leg, or by both legs merged into one cluster (person scores 0.1-0.5) -- continue confirmed
tracks (off static clutter). Chosen on the validation sequences of :mod:`lsn.studies.tracking` (seeds 101-109):
laser MOTA 0.410 / 0.438 / 0.471 / 0.524 / 0.521 for 0.5 / 0.3 / 0.2 / 0.1 / 0.05, switches 114 -> 103 from 0.5
to 0.1. On the annotated benchmark bag (``results/tracking``) the tracks' MOTA goes 0.870 / 0.908 / 0.927 /
0.945 for 0.5 / 0.3 / 0.2 / 0.1 and the followed person's identity switches 12 -> 7, precision 1.000."""


def laser_tracking_detector(detector: Any, min_score: float = LASER_PERSON_SCORE,
                            leg_threshold: float = LASER_LEG_THRESHOLD) -> Any:
    """The laser detector whose people a tracker reads: ``detector`` (a :class:`lsn.laser.LaserLegDetector`) with
    its person threshold (``PairingConfig.min_score``) at ``min_score`` and its leg threshold at
    ``leg_threshold`` (see :data:`LASER_PERSON_SCORE`, :data:`LASER_LEG_THRESHOLD`); the same fitted model."""
    if not (0.0 <= min_score <= 1.0 and 0.0 <= leg_threshold <= 1.0):
        raise InputError(f"laser_tracking_detector: min_score and leg_threshold must lie in [0, 1] (scores), got "
                         f"{min_score}, {leg_threshold}")
    cfg = detector.config
    cfg = dataclasses.replace(cfg, pairing=dataclasses.replace(cfg.pairing, min_score=min_score),
                              classifier=dataclasses.replace(cfg.classifier, threshold=leg_threshold))
    return detector.with_config(cfg)


@dataclass(frozen=True)
class TrackedFrame:
    """One frame of a tracked recording.

    Attributes
    ----------
    stamp : float
    frame_id : str
        The sensor frame of the positions (``"floor"`` for RGB-D and voxel data).
    detections : Any
        The detector's output for the frame (a LaserDetection, a list of RGB-D or voxel detections).
    tracks : list of Track
    sensor_pose : ndarray of shape (4, 4) or None
        Sensor -> fixed frame, when a fixed frame was given.
    data : Any
        The frame's input (the LaserScan, or the cloud), for drawing.
    """

    stamp: float
    frame_id: str
    detections: Any
    tracks: list[Track]
    sensor_pose: np.ndarray | None = None
    data: Any = None

    def to_json(self, decimals: int = 4) -> dict[str, Any]:
        """``{"stamp", "frame_id", "tracks": [...]}`` (the CLI's JSON line)."""
        return {"stamp": round(float(self.stamp), 6), "frame_id": self.frame_id,
                "tracks": [t.to_json(decimals) for t in self.tracks]}


def laser_tracking_config(moving_sensor: bool, base: PeopleTrackingConfig | None = None) -> PeopleTrackingConfig:
    """The tracking config for a laser recording.

    ``moving_sensor``: the scanner may move and no fixed frame is known, so nothing is known to stand
    still in the tracker's frame: the static map and the travel rule are turned off (with them, a
    person a robot follows, still in the robot's frame, would count as static clutter).
    """
    cfg = base if base is not None else PeopleTrackingConfig()
    if not moving_sensor:
        return cfg
    return dataclasses.replace(cfg, use_static_map=False, tracker=dataclasses.replace(cfg.tracker, min_travel=0.0))


def track_laser_bag(
    path: str | os.PathLike[str],
    topic: str,
    detector: Any,
    *,
    fixed_frame: str | None = None,
    config: PeopleTrackingConfig | None = None,
    batch: int = 256,
) -> Iterator[TrackedFrame]:
    """Detect and track the people in the LaserScans of ``topic``.

    Parameters
    ----------
    path : path of the bag
    topic : str
    detector : lsn.laser.LaserLegDetector
        Its people reach the tracker: give it :func:`laser_tracking_detector` (weak people continue tracks).
    fixed_frame : str, optional
        Track in this frame of the bag's ``/tf`` (e.g. ``"odom"``); positions are reported in both.
    config : PeopleTrackingConfig, optional
    batch : int
        Scans detected at once.
    """

    tf = None
    if fixed_frame is not None:

        tf = read_transforms(path)
    pose_of = None if tf is None else (lambda scan: tf.lookup(fixed_frame, scan.frame_id, scan.stamp))
    yield from track_laser_scans(iter_scans(path, topic), detector, config=config, pose_of=pose_of, batch=batch)
    if tf is not None and tf.extrapolated:
        log.warning("%s: %d scans lay outside the recorded transforms to %r (the nearest was used)", path,
                    tf.extrapolated, fixed_frame)


def track_laser_scans(
    scans: Iterable[Any],
    detector: Any,
    *,
    config: PeopleTrackingConfig | None = None,
    pose_of: Callable[[Any], np.ndarray] | None = None,
    batch: int = 256,
) -> Iterator[TrackedFrame]:
    """Detect and track the people in ``scans`` (LaserScans in time order), ``batch`` scans detected at once; one
    tracker over them all (:func:`track_laser_bag` reads them from a bag). ``pose_of``: scan -> its sensor -> fixed
    frame pose (None: the scanner's frame is the fixed one)."""
    if batch < 1:
        raise InputError(f"batch must be >= 1, got {batch}")
    tracking = PeopleTracking(config if config is not None else PeopleTrackingConfig.for_sensor("laser"))
    buf: list = []

    def flush() -> Iterator[TrackedFrame]:
        for scan, det in zip(buf, detector.detect_batch(buf)):
            pose = pose_of(scan) if pose_of is not None else None
            tracks = tracking.step_laser(det, scan, pose)
            yield TrackedFrame(scan.stamp, scan.frame_id, det, tracks, pose, scan)
        buf.clear()

    for scan in scans:
        buf.append(scan)
        if len(buf) >= batch:
            yield from flush()
    yield from flush()


def _cloud_files(folder: Path) -> list[Path]:
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".pcd", ".ply"))
    if not files:
        raise DataFileError(f"{folder}: no .pcd or .ply clouds in this folder")
    return files


def iter_clouds(source: str | os.PathLike[str], topic: str | None = None, rate: float = 10.0
                ) -> Iterator[tuple[float, str, np.ndarray]]:
    """(stamp, name, cloud) of a folder of PCD/PLY files in name order (stamps ``k / rate``) or of a bag's PointCloud2."""
    src = Path(source)
    if src.is_dir() and not (src / "metadata.yaml").is_file():

        if not rate > 0:
            raise InputError(f"rate must be > 0, got {rate}")
        for k, f in enumerate(_cloud_files(src)):
            yield k / rate, f.name, read_cloud(f, organized=True).points
        return

    if topic is None:
        clouds = [t for t, ty in list_topics(src).items() if ty.endswith("PointCloud2")]
        if len(clouds) != 1:
            raise InputError(f"{src}: give --topic, the bag has {len(clouds)} PointCloud2 topics ({', '.join(clouds)})")
        topic = clouds[0]
    for stamp, cloud in iter_pointclouds(src, topic, organized=True):
        yield stamp, topic, cloud.points


def floor_points(cloud: np.ndarray, pose: np.ndarray, stride: int) -> np.ndarray:
    """The finite points (n, 3) of every ``stride``-th row and column of ``cloud`` (h, w, 3) or (n, 3), floor frame."""
    pts = cloud[::stride, ::stride].reshape(-1, 3) if cloud.ndim == 3 else cloud[::stride * stride]
    return transform_points(pts[np.isfinite(pts).all(axis=1)], pose)


def blank_cloud(cloud: np.ndarray) -> bool:
    """Whether ``cloud`` (h, w, 3) or (n, 3) holds too few finite points to detect anything (a blocked camera).

    The RGB-D detector refuses such a cloud (:data:`lsn.rgbd.detector.MIN_POINTS`); while tracking it is a
    frame in which nobody is seen.
    """

    p = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
    with np.errstate(invalid="ignore", over="ignore"):
        return int(np.count_nonzero(np.isfinite(p.sum(axis=1)))) < MIN_POINTS


def track_rgbd_clouds(
    clouds: Iterator[tuple[float, str, np.ndarray]] | Sequence[tuple[float, str, np.ndarray]],
    detector: Any,
    *,
    pose: np.ndarray | None = None,
    floor_plane: Sequence[float] | None = None,
    config: PeopleTrackingConfig | None = None,
) -> Iterator[TrackedFrame]:
    """Detect and track people in the clouds of a fixed RGB-D camera.

    The sensor -> floor pose is ``pose``, or found from ``floor_plane``, or estimated from the
    first cloud (:meth:`SurfaceNormalDetector.resolve_pose`) and kept: the camera does not move.
    Tracks live in that floor frame (``frame_id`` ``"floor"``); ``config`` defaults to
    ``PeopleTrackingConfig.for_sensor("rgbd")``.
    """
    tracking = PeopleTracking(config if config is not None else PeopleTrackingConfig.for_sensor("rgbd"))
    cfg = tracking.cfg
    floor_pose = None if pose is None else np.asarray(pose, dtype=np.float64)
    for stamp, _name, cloud in clouds:
        if floor_pose is None:
            floor_pose = detector.resolve_pose(cloud, floor_plane=floor_plane, auto_floor=floor_plane is None)
        dets = [] if blank_cloud(cloud) else detector.detect(cloud, pose=floor_pose)
        xy = np.array([d.floor_position[:2] for d in dets]).reshape(-1, 2)
        sc = np.array([d.score for d in dets])
        tracks = tracking.step_floor(xy, sc, stamp, floor_points(cloud, floor_pose, cfg.point_stride),
                                     heights=np.array([d.height for d in dets]))
        yield TrackedFrame(stamp, "floor", dets, tracks, None, cloud)


def track_voxel_sequence(
    frames: Iterator[tuple[float, Sequence[np.ndarray], Sequence[np.ndarray]]],
    detector: Any,
    *,
    config: PeopleTrackingConfig | None = None,
) -> Iterator[TrackedFrame]:
    """Detect and track people in frames ``(stamp, clouds, poses)`` of a fixed multi-sensor rig (floor frame);
    ``config`` defaults to ``PeopleTrackingConfig.for_sensor("voxel")``."""
    tracking = PeopleTracking(config if config is not None else PeopleTrackingConfig.for_sensor("voxel"))
    for stamp, clouds, poses in frames:
        analysis = detector.analyse(clouds, poses)
        dets = analysis.detections
        xy = np.array([d.position[:2] for d in dets]).reshape(-1, 2)
        sc = np.array([d.score for d in dets])
        pts, _ = analysis.cloud.points()
        tracks = tracking.step_floor(xy, sc, stamp, pts, heights=np.array([d.height for d in dets]))
        yield TrackedFrame(stamp, "floor", dets, tracks, None, analysis.cloud)
