"""Simulated laser recordings (with an optional camera) for training and testing the leg detector.

Each *sequence* is one room of :mod:`lsn.sim.rooms` with people walking random free
paths (:func:`lsn.sim.sequence.default_world`) in front of a static robot, like the
leg_tracker positive bags, or an empty room, like its negative bag. Every beam carries
the id of the person it hit, so a cluster's true label is known: a leg when most of its
beams hit a person.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.geometry import CameraIntrinsics
from lsn.laser.data import ClusterSet
from lsn.laser.features import FeatureConfig, compute_features
from lsn.laser.segmentation import SegmentationConfig, Segments, segment_scans
from lsn.scan import LaserScan
from lsn.sim.camera import KINECT_V1, DepthCamera, robot_camera_pose
from lsn.sim.geometry import cylinder, oriented_box
from lsn.sim.laser import SCANNER_PRESETS, Laser2D, LaserConfig
from lsn.sim.motion import PeopleTrack, random_path, random_walkers
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import make_scene
from lsn.sim.scene import Mesh, ObjectClass, Scene, SceneObject
from lsn.sim.sequence import SequenceConfig, World, default_world, sensor_start

SCANNERS = tuple(SCANNER_PRESETS)
"""Names of the scanner presets a :class:`SimRecordingConfig` can simulate (:data:`lsn.sim.laser.SCANNER_PRESETS`)."""

PEOPLE_SCANNERS = ("leg_tracker", "sick_lms1xx", "sick_tim", "hokuyo_utm30lx", "hokuyo_urg04lx", "rplidar_a")
"""The scanners people use (and the leg_tracker bags' own): the presets the shipped laser model is trained and
checked on."""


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
    scanner: str = field(
        "leg_tracker", description="a preset of lsn.sim.laser.SCANNER_PRESETS: 'leg_tracker' (768 beams, 270 deg), "
        "'leg_tracker_footprint' (its previous preset), 'lms200', 'benchmark', 'sick_lms1xx', 'sick_tim', "
        "'hokuyo_utm30lx', 'hokuyo_urg04lx' or 'rplidar_a'")
    camera: bool = field(False, description="also render the robot's depth camera (for auto-labelling)")
    camera_scale: float = field(0.5, description="camera image size relative to 640x480 (intrinsics scaled)")
    camera_height: float = field(0.6, description="height of the camera above the floor (m)")
    camera_tilt_deg: float = field(15.0, description="downward pitch of the camera (deg)")
    camera_delay: float = field(0.0, description="the camera frame is taken this long (s) after the scan (walking offset)")
    seed: int = field(0, description="seed of rooms, paths, robot placement and noise")
    mount_height_range: tuple[float, float] = field(
        (0.2, 0.45), description="scanner height above the floor (m) drawn per sequence, uniform in [lo, hi] (robots "
        "carry their scanners at different heights); (0, 0): the scanner preset's mount_height"
    )
    clutter_per_m2: float = field(
        0.1, description="laser-only clutter at leg height (chair and table legs, poles, posts, boxes, corners; "
        ":func:`add_leg_height_clutter`), items per m^2 of the room's floor; 0: the rooms as lsn.sim furnishes them"
    )
    randomise_scanner: bool = field(
        False, description="draw the scanner's range noise, beam width, mixed-pixel share and dropouts anew per "
        "sequence around the preset (:func:`randomised_scanner`: domain randomisation for training)"
    )

    def __post_init__(self) -> None:
        if self.n_sequences < 1 or self.n_frames < 1:
            raise InputError("SimRecordingConfig: n_sequences and n_frames must be >= 1")
        if self.scanner not in SCANNERS:
            raise InputError(f"SimRecordingConfig.scanner must be one of {', '.join(SCANNERS)}, got {self.scanner!r}")
        lo, hi = (float(v) for v in self.mount_height_range)
        object.__setattr__(self, "mount_height_range", (lo, hi))  # a list (JSON, TOML) compares as the tuple
        if (lo, hi) != (0.0, 0.0) and not 0.0 < lo <= hi < 2.0:
            raise InputError(f"SimRecordingConfig.mount_height_range must be (0, 0) or 0 < lo <= hi < 2 m, got {(lo, hi)}")
        if not self.clutter_per_m2 >= 0:
            raise InputError(f"SimRecordingConfig.clutter_per_m2 must be >= 0, got {self.clutter_per_m2}")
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
    intrinsics : CameraIntrinsics or None
        The camera's pinhole intrinsics.
    laser_pose : ndarray of shape (4, 4) or None
        Laser -> world pose of the (static) scanner.
    people : list of ndarray of shape (n_people, 3)
        Per frame, the people in the scene: person id and floor centre x, y in the laser frame (the body's
        centre below the torso); empty lists for a recording made without them.
    """

    name: str
    scans: list[LaserScan]
    person_id: np.ndarray
    laser_to_camera: np.ndarray | None = None
    masks: list[np.ndarray] | None = None
    depths: list[np.ndarray] | None = None
    intrinsics: CameraIntrinsics | None = None
    laser_pose: np.ndarray | None = None
    people: list[np.ndarray] = dataclasses.field(default_factory=list)


def _scanner(name: str) -> LaserConfig:
    return SCANNER_PRESETS[name]


CLUTTER_KINDS = ("chair", "table", "pole", "post", "box", "corner")
"""Kinds of :func:`add_leg_height_clutter` items, drawn with equal probability."""


def _clutter_item(kind: str, x: float, y: float, rng: np.random.Generator) -> list[Mesh]:
    def leg(px: float, py: float, r: float, h: float) -> Mesh:
        return cylinder(np.array([px, py, 0.0]), np.array([px, py, h]), r, segments=16 if r > 0.03 else 8)

    yaw = float(rng.uniform(0, 2 * np.pi))
    c, s_ = math.cos(yaw), math.sin(yaw)

    def at(u: float, v: float) -> tuple[float, float]:
        return x + c * u - s_ * v, y + s_ * u + c * v

    if kind == "chair":  # four legs (square or round section) in a 0.35-0.5 m square, or an office chair's column
        if rng.random() < 0.3:
            return [leg(x, y, float(rng.uniform(0.025, 0.045)), 0.5)]
        a, b, r = float(rng.uniform(0.35, 0.5)) / 2, float(rng.uniform(0.35, 0.5)) / 2, float(rng.uniform(0.01, 0.025))
        if rng.random() < 0.5:
            return [leg(*at(u, v), r, 0.45) for u, v in ((-a, -b), (a, -b), (a, b), (-a, b))]
        return [oriented_box((*at(u, v), 0.225), (2 * r, 2 * r, 0.45), yaw) for u, v in ((-a, -b), (a, -b), (a, b), (-a, b))]
    if kind == "table":  # four legs of a 0.6-1.6 x 0.5-0.9 m table
        a, b, r = float(rng.uniform(0.6, 1.6)) / 2, float(rng.uniform(0.5, 0.9)) / 2, float(rng.uniform(0.015, 0.04))
        return [leg(*at(u, v), r, 0.72) for u, v in ((-a, -b), (a, -b), (a, b), (-a, b))]
    if kind == "pole":  # a thin pole: stand, coat stand, pipe (1.5-5 cm radius)
        return [leg(x, y, float(rng.uniform(0.015, 0.05)), float(rng.uniform(0.5, 1.8)))]
    if kind == "post":  # a round post: bin, pedestal, column, bollard (5-25 cm radius)
        return [leg(x, y, float(rng.uniform(0.05, 0.25)), float(rng.uniform(0.4, 1.2)))]
    if kind == "box":  # a box or cabinet side, 5-60 cm
        return [oriented_box((x, y, 0.3), (float(rng.uniform(0.05, 0.6)), float(rng.uniform(0.05, 0.6)), 0.6), yaw)]
    if kind == "corner":  # an L of two panels: a cupboard or wall corner, a door frame
        la, lb, t = float(rng.uniform(0.1, 0.6)), float(rng.uniform(0.1, 0.6)), float(rng.uniform(0.02, 0.1))
        return [oriented_box((*at(la / 2, 0.0), 0.5), (la, t, 1.0), yaw),
                oriented_box((*at(0.0, lb / 2), 0.5), (t, lb, 1.0), yaw)]
    raise InputError(f"unknown clutter kind {kind!r}; known: {', '.join(CLUTTER_KINDS)}")


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of point ``p`` (2,) to each segment ``a[i] b[i]`` (each (m, 2)); shape (m,)."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * ab - p).T)


def add_leg_height_clutter(
    scene: Scene,
    rng: np.random.Generator,
    per_m2: float,
    keep_clear: Sequence[np.ndarray] = (),
    clearance: float = 0.45,
) -> int:
    """Add laser-only clutter to ``scene`` (in place) on its free floor: the generic things a real indoor scan
    shows at leg height and the furnished rooms of :mod:`lsn.sim.rooms` lack.

    Items (:data:`CLUTTER_KINDS`, equally likely): four chair legs (round or square, 1-2.5 cm) or an office
    chair's column, four table legs (1.5-4 cm), a thin pole (1.5-5 cm), a round post (5-25 cm: bins, pedestals),
    a box (5-60 cm), an L of two panels (a cupboard or wall corner). Their number is ``per_m2`` times the
    scene's floor area (rounded at random); each goes to a free floor point (0.3 m from everything) at least
    ``clearance`` m from every polyline of ``keep_clear`` (walking paths, the sensor's spot).

    Parameters
    ----------
    scene : lsn.sim.scene.Scene
    rng : numpy.random.Generator
    per_m2 : float
    keep_clear : sequence of ndarray of shape (k, 2)
        Polylines (a single point: k = 1) the clutter keeps away from.
    clearance : float

    Returns
    -------
    int
        Items placed.
    """
    area = float(np.prod(np.asarray(scene.bounds_max[:2]) - scene.bounds_min[:2]))
    n = int(np.floor(per_m2 * area + rng.random()))
    lines = [np.asarray(q, dtype=np.float64).reshape(-1, 2) for q in keep_clear]
    seg_a = np.concatenate([q[:-1] if len(q) > 1 else q for q in lines]) if lines else np.zeros((0, 2))
    seg_b = np.concatenate([q[1:] if len(q) > 1 else q for q in lines]) if lines else np.zeros((0, 2))
    cls = {"chair": ObjectClass.CHAIR, "table": ObjectClass.TABLE, "pole": ObjectClass.COAT_STAND,
           "post": ObjectClass.BIN, "box": ObjectClass.BOX, "corner": ObjectClass.CUPBOARD}
    placed = 0
    for _ in range(3 * n):
        if placed == n:
            break
        try:
            xy = random_path(rng, scene, 2, clearance=0.3, min_leg=0.0)[0]
        except InputError:
            break
        kind = CLUTTER_KINDS[int(rng.integers(len(CLUTTER_KINDS)))]
        reach = 0.85 if kind == "table" else 0.35  # how far the item's parts reach from its centre
        if len(seg_a) and _segment_distance(xy, seg_a, seg_b).min() < clearance + reach:
            continue
        for j, mesh in enumerate(_clutter_item(kind, float(xy[0]), float(xy[1]), rng)):
            scene.add(SceneObject(f"laser_clutter_{placed}_{kind}_{j}", cls[kind], mesh))
        placed += 1
    return placed


def _world(room: str, n_people: int, clutter_per_m2: float, rng: np.random.Generator,
           s_rng: np.random.Generator) -> tuple[World, np.ndarray, float]:
    """:func:`lsn.sim.sequence.default_world` (people walking free paths in an empty furnished room) with
    leg-height clutter off their paths and 1 m from the sensor; returns (world, sensor xy, sensor yaw)."""
    base = make_scene(f"{room}_empty", rng)
    walkers = []
    if n_people:
        for n_waypoints in (4, 3, 2):
            try:
                walkers = random_walkers(rng, base, n_people, n_waypoints=n_waypoints, end="stay")
                break
            except InputError:
                continue
        else:
            raise InputError(f"no free floor for {n_people} walkers in the {room}")
    track = PeopleTrack(walkers)
    start, yaw = sensor_start(track.scene_at(base, 0.0), s_rng)
    add_leg_height_clutter(base, rng, clutter_per_m2, [w.waypoints for w in walkers] + [np.asarray(start)[None, :2]],
                           clearance=0.45)
    return (lambda t: track.scene_at(base, t)), start, yaw


def randomised_scanner(base: LaserConfig, rng: np.random.Generator) -> LaserConfig:
    """``base`` with its imperfections drawn anew: range noise x 0.3-2.5 (and per metre x 0.5-2), beam width
    x 0.7-1.6, mixed pixels on 10-60 % of the edge beams, 0-1 % random dropouts. The geometry (beams, step,
    field of view, limits) and the no-return code stay: they are what a scanner is."""
    return dataclasses.replace(
        base,
        noise_sigma=base.noise_sigma * float(rng.uniform(0.3, 2.5)),
        noise_sigma_per_m=base.noise_sigma_per_m * float(rng.uniform(0.5, 2.0)),
        beam_divergence_deg=base.beam_divergence_deg * float(rng.uniform(0.7, 1.6)),
        mixed_prob=float(rng.uniform(0.1, 0.6)),
        dropout_prob=float(rng.uniform(0.0, 0.01)),
    )


def simulate(config: SimRecordingConfig) -> list[SimRecording]:
    """Render the configured sequences (laser, and the camera when ``config.camera``)."""
    laser = Laser2D(_scanner(config.scanner))
    camera = None
    intr = None
    if config.camera:
        s = config.camera_scale
        intr = KINECT_V1.intrinsics.scaled(s)
        camera = DepthCamera(dataclasses.replace(KINECT_V1, intrinsics=intr, invalid_border=(0, 0, 0, 0), colors=False))
    out = []
    root = np.random.default_rng(config.seed)
    for k in range(config.n_sequences):
        room = config.scenes[k % len(config.scenes)]
        seq = SequenceConfig(scene=room, sensor="laser", n_people=config.n_people, seed=config.seed * 1000 + k)
        for attempt in range(5):  # a crowded room may hold no free paths: draw another room
            w_rng, s_rng, n_rng = root.spawn(3)
            try:
                if config.clutter_per_m2 == 0:
                    world = default_world(seq, w_rng)
                    start, yaw = sensor_start(world(0.0), s_rng)
                else:
                    world, start, yaw = _world(room, config.n_people, config.clutter_per_m2, w_rng, s_rng)
                break
            except InputError:
                if attempt == 4:
                    raise
        if config.randomise_scanner:
            laser = Laser2D(randomised_scanner(_scanner(config.scanner), np.random.default_rng([config.seed, k, 2])))
        lpose = laser.pose_at(float(start[0]), float(start[1]), yaw)
        if config.mount_height_range != (0.0, 0.0):
            lpose[2, 3] = np.random.default_rng([config.seed, k, 1]).uniform(*config.mount_height_range)
        cpose = robot_camera_pose(float(start[0]), float(start[1]), yaw, config.camera_height,
                                  math.radians(config.camera_tilt_deg))
        scans, pids, masks, depths, people = [], [], [], [], []
        to_laser = np.linalg.inv(lpose)
        for i in range(config.n_frames):
            t = i / config.frame_rate
            caster = RayCaster(world(t))
            f = laser.render(caster, lpose, n_rng, stamp=t, visibility=False)
            scans.append(f.scan)
            pids.append(f.person_id)
            xy = np.array([to_laser[:2, :3] @ p.position + to_laser[:2, 3] for p in f.people]).reshape(-1, 2)
            people.append(np.column_stack([[p.person_id for p in f.people], xy]).astype(np.float64).reshape(-1, 3))
            if camera is not None:
                cc = caster if config.camera_delay == 0 else RayCaster(world(t + config.camera_delay))
                cf = camera.render(cc, cpose, n_rng, stamp=t + config.camera_delay, visibility=False)
                masks.append(cf.person_id.copy())
                depths.append(cf.points[..., 2].copy())
        rec = SimRecording(f"sim_{room}_{k}", scans, np.asarray(pids), laser_pose=lpose.copy(), people=people)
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
        people = [np.column_stack([np.zeros(len(p)), np.full(len(p), i), p[:, 1:]]) for i, p in enumerate(rec.people)]
        sets.append(ClusterSet(X, y, np.zeros(len(y), dtype=np.int64), seg.scan.copy(), seg.centroids(), [rec.name],
                               feat_config.names, stats, np.concatenate(people).reshape(-1, 4) if people else
                               np.zeros((0, 4))))
    return ClusterSet.concatenate(sets)
