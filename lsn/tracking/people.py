"""People tracking for the three detectors: their outputs as tracker input, and the static map beside the tracker.

:class:`PeopleTracking` runs, per frame: the static-clutter query of the detections
(:class:`~lsn.tracking.static.StaticMap`), the :class:`~lsn.tracking.tracker.Tracker`, and
then adds the frame's non-person points to the map. The ``*_measurements`` functions
turn one frame of a detector into :class:`Measurements`:

* laser (:class:`lsn.laser.LaserDetection`): people at their leg pairs' midpoints; a lone
  leg (the other hidden behind it, the self-occlusion of a walking person) is a
  measurement of the same person with a larger noise (``lone_leg_noise``), so its track
  goes on through the occlusion with both legs' evidence; the static map is queried at
  the legs and learns from the scan points;
* RGB-D (:class:`lsn.rgbd.detector.Detection`): the floor positions; the map learns from
  the cloud's points between knee and head height, in the floor frame;
* voxel rig (:class:`lsn.voxel.detector.VoxelDetection`): the floor positions of the
  boxes' centres; the map learns from the merged voxel cloud.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.scan import LaserScan
from lsn.tracking.static import StaticMap, StaticMapConfig
from lsn.tracking.tracker import Track, Tracker, TrackerConfig, pose_2d

__all__ = [
    "Measurements",
    "PeopleTracking",
    "PeopleTrackingConfig",
    "laser_measurements",
    "points_measurements",
]


_SENSOR_TRAVEL = {"laser": 0.5, "rgbd": 0.3, "voxel": 0.3}  # m, see PeopleTrackingConfig.for_sensor
_SENSOR_CELL_POINTS = {"laser": 1, "rgbd": 1, "voxel": 5}  # points a static-map cell needs in a frame
_SENSOR_HEIGHT_NOISE = {"laser": TrackerConfig.height_noise, "rgbd": 0.0, "voxel": 0.03}  # m; the laser gives none
_SENSOR_REID_SPEED = {"laser": 0.0, "rgbd": 1.0, "voxel": 0.0}  # m/s the re-identification distance grows while lost


@dataclass(frozen=True)
class PeopleTrackingConfig:
    """The tracker, the static-clutter map and how detections become measurements."""

    tracker: TrackerConfig = field(default_factory=TrackerConfig, description="the multi-person tracker")
    static_map: StaticMapConfig = field(default_factory=StaticMapConfig, description="the map of non-person points")
    use_static_map: bool = field(True, description="keep static clutter from starting tracks (off: the tracker alone)")
    min_still_share: float = field(0.5, description="the static map's arrival times (TrackerConfig.still_feeds, "
                                   "fresh_birth_score) are used only while at least this share of a frame's points lie "
                                   "in cells occupied for the map's min_seconds: the sensor stands still in the map's "
                                   "frame (on a robot driving without odometry everything looks new)")
    lone_leg_noise: float = field(0.15, description="laser: position noise (m) of a person seen by one leg only")
    min_height: float = field(0.1, description="RGB-D and voxel: lowest point height (m) the static map learns from")
    max_height: float = field(1.8, description="RGB-D and voxel: highest point height (m) the static map learns from")
    point_stride: int = field(4, description="RGB-D: the static map learns from every k-th row and column of a cloud")

    @classmethod
    def for_sensor(cls, sensor: str) -> PeopleTrackingConfig:
        """The default tracking of one detector's people: ``"laser"``, ``"rgbd"`` or ``"voxel"``.

        They differ in the travel that confirms a track (``TrackerConfig.min_travel``), which must
        be well above what a still object's detections wander:

        * RGB-D and the voxel rig: 0.3 m. A person's position is the centre of a whole body, steady
          to about 5 cm (RGB-D: sd of the detections around the truth across the simulated tracking
          sequences), and people walk in and out of a camera's narrow view, so the time to travel
          counts: on validation sequences (seeds 101-109 of :mod:`lsn.studies.tracking`) 0.5 m cost
          RGB-D 0.07 MOTA and the voxel rig 0.03 in misses, and 0.3 m gave no confirmed track on a
          static object.
        * laser: 0.5 m (leg_tracker's rule). A laser person is the midpoint of a leg pair that
          re-pairs from scan to scan: 0.3 m gave more false positives and switches on the same
          validation sequences, and confirms a jittering chair before the static map learns it.

        and in the points a cell of the static map needs in a frame to count as occupied
        (``StaticMapConfig.min_points``):

        * the voxel rig: 5 voxels. Its Kinect v2 strew mixed pixels along the rays that graze the
          edges of furniture: 1-4 voxels to a 10 cm cell over the free floor beside a bench, at the
          same spots in every frame, so with one voxel enough that floor became static and people
          who walked onto it started no track (a coat stand fills 40-100 voxels a cell, a chair
          10-20). Validation sequences: MOTA 0.775 -> 0.894, misses 344 -> 137, no track on a static
          object (3 to 12 voxels give 0.894-0.899).
        * RGB-D and the laser: 1 point. A chair leg 5 m away is one laser beam; on the RGB-D
          validation sequences 1 to 10 points give the same figures.

        and in how far the detections' heights tell people apart (``TrackerConfig.height_noise``):

        * the voxel rig: 0.03 m. Its ceiling sensors see every head: on the validation sequences a
          person's detected height (top of the box) wanders 0.02 m (median sd; voxels of 4 cm) while
          people differ by 0.09 m (sd); switches 19 -> 13, MOTA 0.896 -> 0.901 (0.05 m: the same).
        * RGB-D: 0 (heights unused). A camera at person height sees people cut off by the image edge
          or by a neighbour: the detected top wanders 0.12 m (median sd), as much as people differ,
          and any noise from 0.03 to 0.12 m gave more switches (23 -> 25-30).
        * the laser gives no heights.

        and in how far a re-identified person may have walked while lost (``TrackerConfig.reid_speed``):

        * RGB-D: 1 m/s (a walking pace). A camera's view is 57 deg wide and people walk out of it and
          back, moving while unseen: on the validation sequences MOTA 0.873 -> 0.889, misses 175 -> 153,
          false positives 13 -> 8, switches 23 -> 23 (0.5 and 1.5 m/s the same within 2 misses).
        * the laser and the voxel rig: 0 (the distance stays ``reid_distance``). The laser sees 270 deg
          and loses people among others: 0.5 / 1 m/s gave 114 / 110 switches against 102 at the same
          MOTA; the voxel rig's ceiling sensors lose nobody for long (no change).
        """
        if sensor not in _SENSOR_TRAVEL:
            raise InputError(f"PeopleTrackingConfig.for_sensor: unknown sensor {sensor!r} (one of {sorted(_SENSOR_TRAVEL)})")
        base = cls()
        tracker = dataclasses.replace(base.tracker, min_travel=_SENSOR_TRAVEL[sensor],
                                      height_noise=_SENSOR_HEIGHT_NOISE[sensor], reid_speed=_SENSOR_REID_SPEED[sensor])
        return dataclasses.replace(base, tracker=tracker,
                                   static_map=dataclasses.replace(base.static_map,
                                                                  min_points=_SENSOR_CELL_POINTS[sensor]))

    def __post_init__(self) -> None:
        if not 0 <= self.min_still_share <= 1:
            raise InputError(f"PeopleTrackingConfig.min_still_share must lie in [0, 1], got {self.min_still_share}")
        if not self.lone_leg_noise > 0:
            raise InputError(f"PeopleTrackingConfig.lone_leg_noise must be > 0, got {self.lone_leg_noise}")
        if not self.min_height < self.max_height:
            raise InputError("PeopleTrackingConfig: min_height must be below max_height")
        if self.point_stride < 1:
            raise InputError(f"PeopleTrackingConfig.point_stride must be >= 1, got {self.point_stride}")


@dataclass(frozen=True)
class Measurements:
    """One frame of detections as the tracker takes them (sensor frame, floor plane).

    Attributes
    ----------
    xy : ndarray of shape (k, 2)
    scores : ndarray of shape (k,)
    noise : ndarray of shape (k,) or None
        Position noise per detection (m); None: the tracker's default.
    probes : ndarray of shape (k, p, 2) or None
        Where to ask the static map about each detection (NaN rows unused); None: at ``xy``.
    points : ndarray of shape (n, 2) or None
        The frame's points for the static map (sensor frame, floor plane).
    height : ndarray of shape (k,) or None
        Each detection's top above the floor (m), an appearance cue the tracker uses to tell people
        apart (NaN: not known); None: no heights (the laser).
    """

    xy: np.ndarray
    scores: np.ndarray
    noise: np.ndarray | None = None
    probes: np.ndarray | None = None
    points: np.ndarray | None = None
    height: np.ndarray | None = None


def laser_measurements(detection: Any, scan: LaserScan | None, lone_leg_noise: float = 0.15,
                       measurement_noise: float = 0.1) -> Measurements:
    """The people of a :class:`~lsn.laser.LaserDetection` (and the points of its scan).

    A person seen by one leg gets ``lone_leg_noise``, a pair ``measurement_noise``; the static
    map is probed at each of the person's legs.
    """
    people = detection.people
    legs = np.asarray(people.legs, dtype=np.int64).reshape(-1, 2)
    leg_xy = np.asarray(detection.legs, dtype=np.float64).reshape(-1, 2)
    probes = np.full((len(legs), 2, 2), np.nan)
    if len(legs):
        probes[:, 0] = leg_xy[legs[:, 0]]
        two = legs[:, 1] >= 0
        probes[two, 1] = leg_xy[legs[two, 1]]
    noise = np.where(legs[:, 1] < 0, lone_leg_noise, measurement_noise)
    return Measurements(np.asarray(people.positions, dtype=np.float64).reshape(-1, 2),
                        np.asarray(people.scores, dtype=np.float64).reshape(-1), noise, probes,
                        scan.points() if scan is not None else None)


def points_measurements(positions: np.ndarray, scores: np.ndarray, points: np.ndarray | None = None,
                        min_height: float = 0.1, max_height: float = 1.8, heights: np.ndarray | None = None
                        ) -> Measurements:
    """Floor-frame detections (RGB-D ``floor_position``, voxel ``position``) and floor-frame points.

    Parameters
    ----------
    positions : ndarray of shape (k, 2) or (k, 3)
        Detections in the floor frame (x, y used).
    scores : ndarray of shape (k,)
    points : ndarray of shape (n, 3), optional
        The frame's points in the floor frame (NaN allowed); those between ``min_height`` and
        ``max_height`` feed the static map.
    heights : ndarray of shape (k,), optional
        Each detection's top above the floor (RGB-D ``height``, voxel ``box_max[2]``).
    """
    pos = np.asarray(positions, dtype=np.float64)
    pos = pos.reshape(-1, pos.shape[-1] if pos.ndim > 1 else 2)[:, :2]
    pts = None
    if points is not None:
        p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore"):
            keep = (p[:, 2] >= min_height) & (p[:, 2] <= max_height)
        pts = p[keep, :2]
    h = None if heights is None else np.asarray(heights, dtype=np.float64).reshape(-1)
    return Measurements(pos, np.asarray(scores, dtype=np.float64).reshape(-1), points=pts, height=h)


class PeopleTracking:
    """The tracker and its static-clutter map for one sensor (see the module docstring).

    Parameters
    ----------
    config : PeopleTrackingConfig, optional

    Attributes
    ----------
    tracker_ : Tracker
    static_map_ : StaticMap or None
    """

    _DEFAULT = PeopleTrackingConfig()

    def __init__(self, config: PeopleTrackingConfig | None = None) -> None:
        self.config = config
        self.reset()

    @property
    def cfg(self) -> PeopleTrackingConfig:
        """The config in use (the default when none was given)."""
        return self.config if self.config is not None else self._DEFAULT

    def reset(self) -> PeopleTracking:
        """Start again: no tracks, an empty map; returns self."""
        cfg = self.cfg
        self.tracker_ = Tracker(cfg.tracker)
        self.static_map_ = StaticMap(cfg.static_map) if cfg.use_static_map else None
        return self

    def step(self, m: Measurements, stamp: float, sensor_pose: np.ndarray | None = None) -> list[Track]:
        """Track one frame; returns the confirmed tracks (see :meth:`Tracker.update`).

        Parameters
        ----------
        m : Measurements
            The frame's detections (sensor frame).
        stamp : float
        sensor_pose : ndarray, optional
            Sensor -> fixed frame (see :func:`~lsn.tracking.tracker.pose_2d`).
        """
        R, t = pose_2d(sensor_pose)
        static = since = None
        smap = self.static_map_
        if smap is not None and len(m.xy):
            probes = m.xy[:, None, :] if m.probes is None else m.probes
            flat = probes.reshape(-1, 2)
            ok = np.isfinite(flat).all(axis=1)
            fixed = flat[ok] if sensor_pose is None else flat[ok] @ R.T + t
            hit, first = np.zeros(len(flat), dtype=bool), np.full(len(flat), np.inf)
            hit[ok], first[ok] = smap.query(fixed)
            static = hit.reshape(probes.shape[:2]).any(axis=1)
            if smap.still_share_ >= self.cfg.min_still_share:  # else the sensor moves in the map's frame
                since = first.reshape(probes.shape[:2]).min(axis=1)
        tracks = self.tracker_.update(m.xy, m.scores, stamp, sensor_pose, noise=m.noise, static=static, height=m.height,
                                      present_since=since)
        if smap is not None and m.points is not None:
            pts = m.points if sensor_pose is None else m.points @ R.T + t
            smap.add(pts, stamp, self.tracker_.confirmed_positions())
        return tracks

    def step_laser(self, detection: Any, scan: LaserScan | None = None,
                   sensor_pose: np.ndarray | None = None) -> list[Track]:
        """Track one :class:`~lsn.laser.LaserDetection` (its scan feeds the static map)."""
        cfg = self.cfg
        # the scan's points only feed the static map: without one they are not computed
        m = laser_measurements(detection, scan if self.static_map_ is not None else None, cfg.lone_leg_noise,
                               cfg.tracker.measurement_noise)
        return self.step(m, float(detection.stamp), sensor_pose)

    def step_floor(self, positions: np.ndarray, scores: np.ndarray, stamp: float,
                   points: np.ndarray | None = None, sensor_pose: np.ndarray | None = None,
                   heights: np.ndarray | None = None) -> list[Track]:
        """Track floor-frame detections (RGB-D ``floor_position``, voxel ``position``); ``points`` (n, 3) floor frame;
        ``heights`` (k,) the detections' tops above the floor."""
        cfg = self.cfg
        m = points_measurements(positions, scores, points, cfg.min_height, cfg.max_height, heights)
        return self.step(m, stamp, sensor_pose)

