"""Simulated laser recordings (with an optional camera) for training and testing the leg detector.

Each *sequence* is one room of :mod:`lsn.sim.rooms` with people walking random free
paths (:func:`lsn.sim.sequence.default_world`) in front of a static robot, like the
leg_tracker positive bags, or an empty room, like its negative bag. Every beam carries
the id of the person it hit, so a cluster's true label is known: a leg when most of its
beams hit a person.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.laser.data import ClusterSet
from lsn.laser.features import FeatureConfig, compute_features
from lsn.laser.segmentation import SegmentationConfig, Segments, segment_scans
from lsn.scan import LaserScan


@dataclass(frozen=True)
class SimRecordingConfig:
    """What to simulate."""

    scenes: tuple[str, ...] = field(
        ("office", "laboratory", "corridor", "living_room", "entrance", "outdoor"),
        description="room kinds, used in turn by the sequences",
    )
    n_sequences: int = field(12, description="sequences (each a new room and new people)")
    n_frames: int = field(40, description="scans per sequence")
    frame_rate: float = field(2.0, description="scans per second (low, so that consecutive scans differ)")
    n_people: int = field(3, description="walking people per sequence (0: empty rooms, all negatives)")
    scanner: str = field("leg_tracker", description="'leg_tracker' (768 beams, 270 deg) or 'lms200' or 'benchmark'")
    camera: bool = field(False, description="also render the robot's depth camera (for auto-labelling)")
    camera_scale: float = field(0.5, description="camera image size relative to 640x480 (intrinsics scaled)")
    camera_height: float = field(0.6, description="height of the camera above the floor (m)")
    camera_tilt_deg: float = field(15.0, description="downward pitch of the camera (deg)")
    camera_delay: float = field(0.0, description="the camera frame is taken this long (s) after the scan (walking offset)")
    seed: int = field(0, description="seed of rooms, paths, robot placement and noise")

    def __post_init__(self) -> None:
        if self.n_sequences < 1 or self.n_frames < 1:
            raise InputError("SimRecordingConfig: n_sequences and n_frames must be >= 1")
        if self.scanner not in ("leg_tracker", "lms200", "benchmark"):
            raise InputError(f"SimRecordingConfig.scanner must be 'leg_tracker', 'lms200' or 'benchmark', got {self.scanner!r}")
        if not 0 < self.camera_scale <= 1:
            raise InputError(f"SimRecordingConfig.camera_scale must lie in (0, 1], got {self.camera_scale}")


@dataclass
class SimRecording:
    """One simulated sequence.

    Attributes
    ----------
    name : str
    scans : list of LaserScan
    person_id : ndarray of shape (n_frames, n_beams), int
        Person hit by each beam (-1: none, no return or a mixed edge beam).
    laser_to_camera : ndarray of shape (4, 4) or None
        Extrinsic: laser frame -> camera optical frame.
    masks : list of ndarray of shape (h, w), int, or None
        Per frame, the person id of each camera pixel (-1 none): the simulator's instance masks.
    depths : list of ndarray of shape (h, w), or None
        Per frame, the camera depth image (m, NaN where nothing was seen).
    intrinsics : tuple (fx, fy, cx, cy, width, height) or None
    """

    name: str
    scans: list[LaserScan]
    person_id: np.ndarray
    laser_to_camera: np.ndarray | None = None
    masks: list[np.ndarray] | None = None
    depths: list[np.ndarray] | None = None
    intrinsics: tuple[float, float, float, float, int, int] | None = None


def _scanner(name: str):  # noqa: ANN202 - a lsn.sim.laser.LaserConfig
    from lsn.sim.laser import BENCHMARK_SCANNER, LEG_TRACKER_SCANNER, SICK_LMS200

    return {"leg_tracker": LEG_TRACKER_SCANNER, "lms200": SICK_LMS200, "benchmark": BENCHMARK_SCANNER}[name]


def simulate(config: SimRecordingConfig) -> list[SimRecording]:
    """Render the configured sequences (laser, and the camera when ``config.camera``)."""
    from lsn.sim.camera import KINECT_V1, DepthCamera, robot_camera_pose
    from lsn.sim.frames import CameraIntrinsics
    from lsn.sim.laser import Laser2D
    from lsn.sim.raycast import RayCaster
    from lsn.sim.sequence import SequenceConfig, _sensor_start, default_world

    laser = Laser2D(_scanner(config.scanner))
    camera = None
    intr = None
    if config.camera:
        s = config.camera_scale
        w, h = int(round(640 * s)), int(round(480 * s))
        ci = CameraIntrinsics(width=w, height=h, fx=525.0 * s, fy=525.0 * s, cx=(w - 1) / 2, cy=(h - 1) / 2)
        import dataclasses

        camera = DepthCamera(dataclasses.replace(KINECT_V1, intrinsics=ci, invalid_border=(0, 0, 0, 0), colors=False))
        intr = (ci.fx, ci.fy, ci.cx, ci.cy, ci.width, ci.height)
    out = []
    root = np.random.default_rng(config.seed)
    for k in range(config.n_sequences):
        room = config.scenes[k % len(config.scenes)]
        seq = SequenceConfig(scene=room, sensor="laser", n_people=config.n_people, seed=config.seed * 1000 + k)
        for attempt in range(5):  # a crowded room may hold no free paths: draw another room
            w_rng, s_rng, n_rng = root.spawn(3)
            try:
                world = default_world(seq, w_rng)
                break
            except InputError:
                if attempt == 4:
                    raise
        first = world(0.0)
        start, yaw = _sensor_start(first, s_rng)
        lpose = laser.pose_at(float(start[0]), float(start[1]), yaw)
        cpose = robot_camera_pose(float(start[0]), float(start[1]), yaw, config.camera_height,
                                  math.radians(config.camera_tilt_deg))
        scans, pids, masks, depths = [], [], [], []
        for i in range(config.n_frames):
            t = i / config.frame_rate
            caster = RayCaster(world(t))
            f = laser.render(caster, lpose, n_rng, stamp=t, visibility=False)
            scans.append(f.scan)
            pids.append(f.person_id)
            if camera is not None:
                cc = caster if config.camera_delay == 0 else RayCaster(world(t + config.camera_delay))
                cf = camera.render(cc, cpose, n_rng, stamp=t + config.camera_delay, visibility=False)
                masks.append(cf.person_id.copy())
                depths.append(cf.points[..., 2].copy())
        rec = SimRecording(f"sim_{room}_{k}", scans, np.asarray(pids))
        if camera is not None:
            rec.laser_to_camera = np.linalg.inv(cpose) @ lpose
            rec.masks, rec.depths, rec.intrinsics = masks, depths, intr
        out.append(rec)
    return out


def truth_labels(seg: Segments, person_id: np.ndarray, min_fraction: float = 0.5) -> np.ndarray:
    """True label of every cluster: 1 when at least ``min_fraction`` of its beams hit a person.

    Parameters
    ----------
    seg : Segments
        Clusters of the scans whose beams ``person_id`` describes.
    person_id : ndarray of shape (n_scans, n_beams)
    min_fraction : float

    Returns
    -------
    ndarray of shape (n_clusters,), int
    """
    if seg.n_clusters == 0:
        return np.zeros(0, dtype=np.int64)
    hit = person_id[seg.scan[seg.cluster], seg.beam] >= 0
    frac = np.add.reduceat(hit.astype(np.float64), seg.start) / seg.count
    return (frac >= min_fraction).astype(np.int64)


def cluster_sets(
    recordings: Sequence[SimRecording], seg_config: SegmentationConfig, feat_config: FeatureConfig
) -> ClusterSet:
    """Features and true labels of the clusters of simulated recordings (one source per recording)."""
    sets = []
    for rec in recordings:
        seg = segment_scans(rec.scans, seg_config)
        X = compute_features(seg, feat_config)
        y = truth_labels(seg, rec.person_id)
        stats = {rec.name: {"scans": len(rec.scans), "clusters": int(seg.n_clusters), "legs": int(y.sum())}}
        sets.append(ClusterSet(X, y, np.zeros(len(y), dtype=np.int64), seg.scan.copy(), seg.centroids(), [rec.name],
                               feat_config.names, stats))
    return ClusterSet.concatenate(sets)
