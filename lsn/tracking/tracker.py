"""A multi-person tracker on the floor plane for any detector's output.

Each frame (:meth:`Tracker.update`):

1. the detections are moved into the fixed frame with the sensor pose (odometry, or the
   identity for a sensor that does not move);
2. every track is predicted to the frame's stamp (constant velocity, :mod:`lsn.tracking.kalman`);
3. association, Hungarian on the negative log-likelihood ``d^2 + ln det S`` (``d`` the
   Mahalanobis distance), gated by ``d^2`` and by a metric distance that grows while a
   track coasts, each track free to stay unmatched at the cost of the worst pair the gates
   admit (rather than matching as many tracks as possible), in two rounds as ByteTrack does:
   first the detections scoring at least
   ``birth_score``, then the weaker ones for the confirmed tracks still unmatched (a weak
   detection continues a confirmed track but neither starts nor confirms one: a laser person
   seen by one leg, or by both legs merged into one cluster, scores 0.1-0.5 and keeps their
   track going; a weak detection on static clutter feeds no track, or a track whose person
   walked past a chair the detector scores 0.2 would settle on the chair). With a static map
   (``present_since`` given) a detection off static clutter scoring at least
   ``fresh_birth_score`` whose points arrived within ``fresh_time`` counts as strong: a
   walker seen by one leg at person score 0.2-0.5 starts a track, which still needs its
   hits and its travel to be confirmed; clutter that stood there for longer does not. Where the
   detector gives heights (the tops of the
   people above the floor), each track keeps an estimate of its person's height (a Kalman filter
   of one random-walk state, ``height_noise``, ``height_drift``) and the squared normalised
   height difference, at most 9 (three standard deviations: a person cut off by the field of
   view, or sitting down, still matches), adds to the cost: two people side by side keep their
   tracks. A strong detection on static clutter
   (:class:`~lsn.tracking.static.StaticMap`) may continue a confirmed track last detected
   within ``gate_distance`` of it -- a person walking past a chair is still there -- but
   neither starts nor feeds a tentative one, nor draws a coasting track from afar;
4. matched tracks are updated; a strong detection matched to nothing, not on static
   clutter, starts a tentative track;
5. life cycle: a tentative track is confirmed, and given the next public id, once it was
   detected in ``confirm_hits`` of its last ``confirm_window`` frames *and* it has moved
   ``min_travel`` metres (what never moves is not a person: leg_tracker's rule) or its
   smoothed score has stayed at least ``static_score`` for ``score_confirm_time`` seconds.
   With a static map beside the tracker, that is longer than the map takes to learn what
   stands still (``StaticMapConfig.min_seconds``), so a still object the detector scores
   high has become clutter, and starves, before it could be confirmed. A track that
   re-identifies a lost person (6. below) needs the M of N hits alone: that person's track
   had moved (someone who walked behind a neighbour and stands still when seen again is
   not a new object to be proven by motion). A tentative track
   that falls below M of N hits is dropped. A track without detections coasts on its
   constant-velocity prediction, its covariance growing; it is reported while its
   position standard deviation is at most ``report_std`` and deleted once it exceeds
   ``max_std`` (so how long a track survives a gap depends on how well its motion is
   known, not on a frame count), or once no strong detection off static clutter has fed
   it for ``max_weak_time`` seconds: weak detections and clutter continue a track through
   a hard stretch but cannot keep it alive, so a track drawn onto a wall or onto clutter
   that the static map never learnt (its points lie next to the track, so they are left
   out of the map) dies. One kind of weak detection does keep it alive (``still_feeds``,
   with a static map only): one off static clutter whose points arrived no earlier than
   ``still_margin`` before the track stopped there (stayed within ``still_radius``; it has left
   once it stayed farther for ``still_hold``: a neighbour's detection dragging it off for a few
   frames does not count) -- a
   person who walked up and stands, seen by one leg at person score 0.2-0.4 for as long as
   they stand; a chair or a wall the track was drawn onto was there before it came.
6. re-identification: a track confirmed now whose first detection came at most ``reid_time``
   seconds after a confirmed track's last one, and within ``reid_distance`` metres (plus
   ``reid_speed`` times that gap) of where that one was last detected, takes its id --
   whether the old track was deleted or still coasts (it is then deleted) -- unless their
   heights, both known, differ by three standard deviations. A person who was missed for a moment, or whose detection jumped outside the
   gates (half the body hidden by a neighbour), keeps one id.

Tracks live in the fixed frame; each reported :class:`Track` also gives its position in
the sensor frame of the frame just processed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from lsn.config import field
from lsn.errors import InputError
from lsn.geometry import validate_pose
from lsn.tracking import kalman

__all__ = ["Track", "Tracker", "TrackerConfig", "pose_2d"]

log = logging.getLogger(__name__)

_POPCOUNT = np.array([bin(i).count("1") for i in range(1 << 16)], dtype=np.int64)
_FORBIDDEN = 1e9
_HEIGHT_CAP = 9.0  # (3 standard deviations)^2: the most a height difference adds to a match's cost


@dataclass(frozen=True)
class TrackerConfig:
    """The person tracker: motion model, association gates and track life cycle."""

    process_noise: float = field(2.0, description="spectral density q of the white acceleration noise (m^2/s^3)")
    measurement_noise: float = field(0.1, description="standard deviation of a detection's position (m)")
    initial_speed_std: float = field(1.0, description="standard deviation of a new track's unknown velocity (m/s)")
    gate_mahalanobis: float = field(13.8, description="largest squared Mahalanobis distance of a match (chi2, 2 dof, 99.9 %)")
    gate_distance: float = field(1.0, description="largest distance (m) between a track just updated and its detection")
    gate_speed: float = field(1.5, description="the distance gate grows by this (m/s) times the time since the track's "
                              "last detection")
    min_score: float = field(0.0, description="detections scoring less are ignored")
    birth_score: float = field(0.5, description="detections scoring at least this start and confirm tracks and are "
                               "matched first; weaker ones only continue confirmed tracks")
    confirm_hits: int = field(3, description="M: detections in the last N frames that confirm a track")
    confirm_window: int = field(5, description="N: the window (frames) of the M-of-N confirmation, at most 16")
    min_travel: float = field(0.5, description="a track is confirmed only after moving this far (m) from where it "
                              "started (or after scoring static_score for score_confirm_time)")
    static_score: float = field(0.9, description="a track whose smoothed score stays at least this for score_confirm_time "
                                "is confirmed without moving")
    score_confirm_time: float = field(3.0, description="seconds of static_score that confirm a track that does not move "
                                      "(longer than the static map's min_seconds)")
    report_std: float = field(0.3, description="confirmed tracks are reported while their position standard deviation "
                              "(m, largest axis) is at most this")
    max_std: float = field(1.5, description="a track is deleted once its position standard deviation exceeds this (m)")
    max_weak_time: float = field(2.0, description="a confirmed track that no detection scoring birth_score off static "
                                 "clutter fed for this long (s) is deleted")
    still_feeds: bool = field(True, description="a weak detection off static clutter keeps a confirmed track alive when "
                              "what it sees arrived no earlier than the track stopped there (needs present_since, "
                              "the static map's; a person who walked up and stands, seen by one leg)")
    still_radius: float = field(0.5, description="a track has stopped where it has stayed within this distance (m)")
    still_hold: float = field(1.0, description="a track has left where it stood once it has stayed farther than "
                              "still_radius away for this long (s)")
    still_margin: float = field(0.5, description="what a weak detection sees may have arrived this long (s) before "
                                "its track stopped there (a person's last step lands before the track settles)")
    fresh_birth_score: float = field(0.2, description="with present_since, a detection off static clutter scoring at "
                                     "least this whose points arrived within fresh_time counts as strong (starts, "
                                     "confirms and feeds tracks); 1: off")
    fresh_time: float = field(1.0, description="... arrived within this many seconds (s)")
    score_smoothing: float = field(0.3, description="weight of a new detection's score in the track's running score")
    clutter_continues: bool = field(True, description="a detection on static clutter scoring birth_score may continue "
                                    "a confirmed track last detected within gate_distance of it (weaker ones never do; "
                                    "off: it feeds no track at all)")
    reid_time: float = field(2.0, description="a new track whose first detection came at most this many seconds after "
                             "a confirmed track's last one (since deleted, or coasting), within reid_distance of where "
                             "that one was last detected, takes its id when confirmed (0: never)")
    reid_distance: float = field(1.0, description="how far (m) a re-identified track may start from where the lost "
                                 "one was last detected")
    reid_speed: float = field(0.0, description="the re-identification distance grows by this (m/s) times the time "
                              "the person was lost (someone who walked out of a camera's view and back)")
    height_noise: float = field(0.05, description="standard deviation (m) of a detection's height (its top above the "
                                "floor, when the detector gives one): a track keeps an estimate of its person's height, "
                                "and association and re-identification prefer a detection of that height (0: heights "
                                "unused)")
    height_drift: float = field(0.05, description="how fast (m per sqrt(s)) a person's height may change (bending, "
                                "sitting down): the random walk of the track's height estimate")

    def __post_init__(self) -> None:
        if not all(0 < v <= 1e3 for v in (self.process_noise, self.measurement_noise, self.initial_speed_std)):
            # 1e308 overflowed the covariances into inf and the assignment into "cost matrix is infeasible"
            raise InputError("TrackerConfig: process_noise, measurement_noise and initial_speed_std must lie in "
                             f"(0, 1000], got {self.process_noise}, {self.measurement_noise}, {self.initial_speed_std}")
        if not (0 < self.gate_mahalanobis <= 1e6 and 0 < self.gate_distance <= 1e3 and 0 <= self.gate_speed <= 1e3):
            # an infinite gate made NaN distances (0 * inf) in the assignment
            raise InputError("TrackerConfig: need finite gates, 0 < gate_mahalanobis <= 1e6, 0 < gate_distance <= 1000 m, "
                             f"0 <= gate_speed <= 1000 m/s, got {self.gate_mahalanobis}, {self.gate_distance}, "
                             f"{self.gate_speed}")
        if not 1 <= self.confirm_hits <= self.confirm_window <= 16:
            raise InputError(f"TrackerConfig: need 1 <= confirm_hits <= confirm_window <= 16, got "
                             f"{self.confirm_hits}, {self.confirm_window}")
        if not 0 < self.report_std <= self.max_std:
            raise InputError(f"TrackerConfig: need 0 < report_std <= max_std, got {self.report_std}, {self.max_std}")
        if self.max_std < self.measurement_noise:
            raise InputError(f"TrackerConfig.max_std ({self.max_std}) must be at least measurement_noise "
                             f"({self.measurement_noise}): a new track would be deleted at once")
        if self.min_travel < 0 or self.score_confirm_time < 0 or self.max_weak_time < 0:
            raise InputError("TrackerConfig: min_travel, score_confirm_time and max_weak_time must be >= 0")
        if not (0 <= self.reid_time <= 1e4 and 0 < self.reid_distance <= 1e3 and 0 <= self.reid_speed <= 1e3):
            raise InputError(f"TrackerConfig: need 0 <= reid_time <= 10000 s, 0 < reid_distance <= 1000 m and "
                             f"0 <= reid_speed <= 1000 m/s, got {self.reid_time}, {self.reid_distance}, {self.reid_speed}")
        if not (0 <= self.height_noise <= 10 and 0 <= self.height_drift <= 10):
            raise InputError(f"TrackerConfig: height_noise and height_drift must lie in [0, 10] m, got "
                             f"{self.height_noise}, {self.height_drift}")
        if not (0 <= self.fresh_birth_score <= 1 and 0 <= self.fresh_time <= 1e4):
            raise InputError(f"TrackerConfig: need 0 <= fresh_birth_score <= 1 and 0 <= fresh_time <= 10000 s, got "
                             f"{self.fresh_birth_score}, {self.fresh_time}")
        if not (0 < self.still_radius <= 100 and 0 <= self.still_margin <= 1e4 and 0 <= self.still_hold <= 1e4):
            raise InputError(f"TrackerConfig: need 0 < still_radius <= 100 m, 0 <= still_margin <= 10000 s and "
                             f"0 <= still_hold <= 10000 s, got {self.still_radius}, {self.still_margin}, {self.still_hold}")
        if not 0 < self.score_smoothing <= 1:
            raise InputError(f"TrackerConfig.score_smoothing must lie in (0, 1], got {self.score_smoothing}")


@dataclass(frozen=True)
class Track:
    """A confirmed person track after one frame.

    Attributes
    ----------
    id : int
        Stable id, given at confirmation (1, 2, ...).
    position : ndarray of shape (2,)
        Filtered position in the sensor frame of this frame.
    fixed_position : ndarray of shape (2,)
        Filtered position in the fixed frame.
    velocity : ndarray of shape (2,)
        Filtered velocity in the fixed frame (m/s).
    score : float
        Running (exponentially smoothed) detection score.
    age : float
        Seconds since the track's first detection.
    hits : int
        Frames in which it was detected.
    misses : int
        Frames in a row without a detection (0: detected in this frame).
    height : float
        Estimated height of the person (m, the detections' tops above the floor); NaN when the
        detector gives none (the laser).
    """

    id: int
    position: np.ndarray
    fixed_position: np.ndarray
    velocity: np.ndarray
    score: float
    age: float
    hits: int
    misses: int
    height: float = float("nan")

    def to_json(self, decimals: int = 4) -> dict[str, Any]:
        """``{"id", "position", "fixed_position", "velocity", "score", "age"}`` (the CLI's JSON form), and ``"height"``
        when known."""
        out = {
            "id": int(self.id),
            "position": np.round(self.position, decimals).tolist(),
            "fixed_position": np.round(self.fixed_position, decimals).tolist(),
            "velocity": np.round(self.velocity, decimals).tolist(),
            "score": round(float(self.score), decimals),
            "age": round(float(self.age), 3),
        }
        if np.isfinite(self.height):
            out["height"] = round(float(self.height), decimals)
        return out


def pose_2d(pose: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (2, 2) and translation (2,) of a sensor -> fixed pose on the floor plane.

    Parameters
    ----------
    pose : ndarray of shape (3,) ``(x, y, yaw)``, (3, 3) homogeneous 2D, or (4, 4) 3D; None: the identity
        A 4x4 pose (checked by :func:`lsn.geometry.validate_pose`) gives its translation's x, y and
        the yaw of its x axis seen from above (a scanner tilted a little stays a rotation on the floor).
    """
    if pose is None:
        return np.eye(2), np.zeros(2)
    p = np.asarray(pose, dtype=np.float64)
    if p.shape == (3,):
        c, s = np.cos(p[2]), np.sin(p[2])
        return np.array([[c, -s], [s, c]]), p[:2].copy()
    if p.shape == (3, 3):
        return p[:2, :2].copy(), p[:2, 2].copy()
    if p.shape == (4, 4):
        p = validate_pose(p, "sensor_pose")
        yaw = np.arctan2(p[1, 0], p[0, 0])
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, -s], [s, c]]), p[:2, 3].copy()
    raise InputError(f"sensor_pose must be (x, y, yaw), a 3x3 or a 4x4 matrix, got shape {p.shape}")


def _position_std(P: np.ndarray) -> np.ndarray:
    """Standard deviation along the worst axis of each track's position, shape (n,)."""
    a, b, c = P[:, 0, 0], P[:, 0, 1], P[:, 1, 1]
    return np.sqrt(0.5 * (a + c) + np.sqrt(0.25 * (a - c) ** 2 + b * b))


_STATE = ("_x", "_P", "_id", "_hist", "_hits", "_frames", "_misses", "_last", "_fed", "_anchor", "_travel", "_score",
          "_high", "_born", "_seen", "_h", "_hv", "_still_at", "_still_since", "_away", "_stay_at", "_stay_since")


class Tracker:
    """Multi-person tracker (see the module docstring).

    Parameters
    ----------
    config : TrackerConfig, optional

    Attributes
    ----------
    frames_ : int
        Frames processed.
    last_stamp_ : float or None
    """

    _DEFAULT = TrackerConfig()

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config
        self.reset()

    @property
    def cfg(self) -> TrackerConfig:
        """The config in use (the default when none was given)."""
        return self.config if self.config is not None else self._DEFAULT

    def reset(self) -> Tracker:
        """Forget every track (the next id is 1 again); returns self."""
        self._x = np.zeros((0, 4))
        self._P = np.zeros((0, 4, 4))
        self._id = np.zeros(0, dtype=np.int64)  # -1 while tentative
        self._hist = np.zeros(0, dtype=np.int64)  # bit k: detected k frames ago
        self._hits = np.zeros(0, dtype=np.int64)
        self._frames = np.zeros(0, dtype=np.int64)  # frames since birth
        self._misses = np.zeros(0, dtype=np.int64)  # frames in a row without a detection
        self._last = np.zeros(0)  # stamp of the last detection
        self._fed = np.zeros(0)  # stamp of the last strong detection not on static clutter
        self._anchor = np.zeros((0, 2))
        self._travel = np.zeros(0)
        self._score = np.zeros(0)
        self._high = np.zeros(0)  # since when the running score is >= static_score (NaN: it is not)
        self._born = np.zeros(0)
        self._std = np.zeros(0)  # position std of each track, set by the life cycle
        self._seen = np.zeros((0, 2))  # filtered position just after the last detection
        self._h = np.zeros(0)  # estimated height of the person (NaN: none measured)
        self._hv = np.zeros(0)  # its variance
        self._still_at = np.zeros((0, 2))  # where the track has stayed within still_radius since _still_since
        self._still_since = np.zeros(0)
        self._away = np.zeros(0)  # since when the track is farther than still_radius from _still_at (NaN: it is not)
        self._stay_at = np.zeros((0, 2))  # the same without the hold: where it has been within still_radius since
        self._stay_since = np.zeros(0)
        # deleted confirmed tracks: id, seen, last, height, its variance
        self._lost = (np.zeros(0, dtype=np.int64), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))
        self._next_id = 1
        self.frames_ = 0
        self.last_stamp_: float | None = None
        self._R, self._t = np.eye(2), np.zeros(2)
        return self

    # ------------------------------------------------------------------ one frame
    def update(
        self,
        detections_xy: np.ndarray,
        scores: np.ndarray | None,
        stamp: float,
        sensor_pose: np.ndarray | None = None,
        *,
        noise: np.ndarray | None = None,
        static: np.ndarray | None = None,
        height: np.ndarray | None = None,
        present_since: np.ndarray | None = None,
    ) -> list[Track]:
        """Track one frame's detections.

        Parameters
        ----------
        detections_xy : ndarray of shape (k, 2)
            People detected in this frame, sensor frame (x, y on the floor plane).
        scores : ndarray of shape (k,), optional
            Their scores (default 1).
        stamp : float
            Time of the frame (s); a stamp before the previous one counts as no time passing.
        sensor_pose : ndarray, optional
            Sensor -> fixed frame (see :func:`pose_2d`); None: the sensor frame is the fixed frame.
        noise : ndarray of shape (k,), optional
            Standard deviation of each detection's position (m); default ``measurement_noise``.
        static : ndarray of shape (k,), bool, optional
            Detections on static clutter (:meth:`StaticMap.is_static`, fixed frame): they may continue a
            confirmed track but neither start nor feed a tentative one.
        height : ndarray of shape (k,), optional
            Each detection's top above the floor (m; NaN: not known), which tells people of different
            heights apart (``height_noise``).
        present_since : ndarray of shape (k,), optional
            Since when (s) something has stood at each detection without a break, whoever it was
            (:meth:`StaticMap.query`; inf: nothing). With it, a weak detection off static clutter
            keeps a confirmed track alive when what it sees came no earlier than the track stopped there
            (``still_feeds``): a person who walked up and stands, seen by one leg; not a chair the track
            was drawn onto.

        Returns
        -------
        list of Track
            The confirmed tracks whose position standard deviation is at most ``report_std``, by id.
        """
        cfg = self.cfg
        z = np.asarray(detections_xy, dtype=np.float64).reshape(-1, 2)
        k = z.shape[0]
        sc = np.ones(k) if scores is None else np.asarray(scores, dtype=np.float64).reshape(-1)
        r = np.full(k, cfg.measurement_noise) if noise is None else np.asarray(noise, dtype=np.float64).reshape(-1)
        st = np.zeros(k, dtype=bool) if static is None else np.asarray(static, dtype=bool).reshape(-1)
        hz = np.full(k, np.nan) if height is None or cfg.height_noise <= 0 else np.asarray(height, dtype=np.float64).reshape(-1)
        ps = None if present_since is None else np.asarray(present_since, dtype=np.float64).reshape(-1)
        if sc.shape[0] != k or r.shape[0] != k or st.shape[0] != k or hz.shape[0] != k or (ps is not None and ps.shape[0] != k):
            raise InputError(f"Tracker.update: {k} detections but {sc.shape[0]} scores, {r.shape[0]} noises, "
                             f"{st.shape[0]} static flags, {hz.shape[0]} heights"
                             + ("" if ps is None else f", {ps.shape[0]} present_since"))
        if ps is not None and np.isnan(ps).any():
            raise InputError("Tracker.update: present_since must not be NaN (inf: nothing there)")
        if np.isinf(hz).any():
            raise InputError("Tracker.update: heights must be finite or NaN (not known)")
        if not (np.isfinite(z).all() and np.isfinite(sc).all() and np.all(r > 0)):
            raise InputError("Tracker.update: detections and scores must be finite, noise > 0")
        if not np.isfinite(stamp):
            raise InputError(f"Tracker.update: stamp must be finite, got {stamp}")
        self._R, self._t = pose_2d(sensor_pose)
        now = float(stamp) if self.last_stamp_ is None else max(self.last_stamp_, float(stamp))
        zf = z if sensor_pose is None else z @ self._R.T + self._t
        keep = sc >= cfg.min_score
        if not keep.all():
            zf, sc, r, st, hz = zf[keep], sc[keep], r[keep], st[keep], hz[keep]
            ps = None if ps is None else ps[keep]
        # Step 1: predict every track to this stamp.
        dt = 0.0 if self.last_stamp_ is None else now - self.last_stamp_
        self._x, self._P = kalman.predict(self._x, self._P, dt, cfg.process_noise)
        self._hv += cfg.height_drift**2 * dt
        # Step 2: associate, strong detections first, then weak ones off static clutter for the confirmed tracks
        # left; a strong detection on static clutter may continue a confirmed track only.
        n = self._x.shape[0]
        det_of = np.full(n, -1, dtype=np.int64)
        strong = sc >= cfg.birth_score
        if ps is not None and cfg.fresh_birth_score < cfg.birth_score:  # what just arrived counts as strong
            strong |= ~st & (sc >= cfg.fresh_birth_score) & (ps >= now - cfg.fresh_time)
        free_tracks = np.arange(n)
        coast = (self.last_stamp_ if self.last_stamp_ is not None else now) - self._last  # s without a detection
        for weak, pool in ((False, np.flatnonzero(strong)), (True, np.flatnonzero(~strong))):
            if weak:  # weak evidence goes on with a person already believed in, off static clutter; it confirms nobody
                free_tracks = free_tracks[self._id[free_tracks] >= 0]
                pool = pool[~st[pool]]
            if not len(pool) or not len(free_tracks):
                continue
            ti, dj = self._associate(free_tracks, zf[pool], r[pool], st[pool], coast[free_tracks], hz[pool])
            det_of[ti] = pool[dj]
            free_tracks = np.flatnonzero(det_of < 0)
        matched = det_of >= 0
        # Step 3: update the matched tracks; everyone's history moves on by one frame.
        mi = np.flatnonzero(matched)
        if len(mi):
            dj = det_of[mi]
            self._x[mi], self._P[mi] = kalman.update(self._x[mi], self._P[mi], zf[dj], r[dj])
            a = cfg.score_smoothing
            self._score[mi] = (1 - a) * self._score[mi] + a * sc[dj]
            self._last[mi] = now
            self._seen[mi] = self._x[mi, :2]
            feeds = ~st[dj] & strong[dj]
            if ps is not None and cfg.still_feeds:  # what came when the track stopped there: its person
                feeds |= ~st[dj] & (ps[dj] >= self._still_since[mi] - cfg.still_margin)
            self._fed[mi[feeds]] = now
            self._update_height(mi, hz[dj])
        self._hist = ((self._hist << 1) | matched) & 0xFFFF
        self._hits += matched
        self._misses = np.where(matched, 0, self._misses + 1)
        self._frames += 1
        if n:
            # where the track has stayed (within still_radius) and since when; it has left where it stood once it
            # stays away for still_hold (a neighbour's detection may drag it off for a few frames), and then stands
            # where it has been since it came there
            xy = self._x[:, :2]
            left = np.hypot(*(xy - self._stay_at).T) > cfg.still_radius
            self._stay_at[left], self._stay_since[left] = xy[left], now
            out = np.hypot(*(xy - self._still_at).T) > cfg.still_radius
            self._away[~out] = np.nan
            self._away[out & np.isnan(self._away)] = now
            moved = out & (now - self._away >= cfg.still_hold)
            self._still_at[moved], self._still_since[moved] = self._stay_at[moved], self._stay_since[moved]
            self._away[moved] = np.nan
            off = self._x[:, :2] - self._anchor
            np.maximum(self._travel, np.sqrt(off[:, 0] ** 2 + off[:, 1] ** 2), out=self._travel)
            high = self._score >= cfg.static_score
            self._high[~high] = np.nan
            self._high[high & np.isnan(self._high)] = now
        # Step 4: births from the strong detections nobody took (not on static clutter).
        used = np.zeros(len(zf), dtype=bool)
        used[det_of[matched]] = True
        born = np.flatnonzero(~used & strong & ~st)
        if len(born):
            self._birth(zf[born], sc[born], r[born], now, hz[born])
        # Step 5: life cycle.
        self._life_cycle(now)
        self.last_stamp_ = now
        self.frames_ += 1
        return self.tracks()

    def _associate(self, tracks: np.ndarray, z: np.ndarray, r: np.ndarray, static: np.ndarray, coast: np.ndarray,
                   hz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hungarian matching of ``tracks`` (indices) to detections ``z`` (m, 2) within the gates; ``coast``: the
        tracks' seconds without a detection before this frame; ``hz``: the detections' heights (NaN: not known)."""
        cfg = self.cfg
        P = self._P[tracks, :2, :2].reshape(-1, 4)  # rows (xx, xy, yx, yy)
        xy = self._x[tracks, :2]
        dx = z[:, 0] - xy[:, :1]  # (n, m)
        dy = z[:, 1] - xy[:, 1:]
        r2 = r**2
        sxx = P[:, :1] + r2
        syy = P[:, 3:] + r2
        sxy = P[:, 1:2]
        det = sxx * syy - sxy * sxy
        m2 = (syy * dx**2 - 2 * sxy * dx * dy + sxx * dy**2) / det
        reach = cfg.gate_distance + cfg.gate_speed * coast
        ok = (m2 <= cfg.gate_mahalanobis) & (dx**2 + dy**2 <= (reach**2)[:, None])
        if cfg.clutter_continues:
            ok &= ~(static[None, :] & (self._id[tracks] < 0)[:, None])  # clutter feeds no tentative track
            # nor a track last detected farther than gate_distance from it: the gate grows while a track coasts,
            # and a track that lost its person jumped 1.3-1.7 m onto a coat stand or a chair
            sx = z[:, 0] - self._seen[tracks, :1]
            sy = z[:, 1] - self._seen[tracks, 1:]
            ok &= ~(static[None, :] & (sx**2 + sy**2 > cfg.gate_distance**2))
        else:
            ok &= ~static[None, :]
        if not ok.any():
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        heights = self._height_cost(tracks, hz)
        cost = np.where(ok, m2 + np.log(det) + heights, _FORBIDDEN)
        # Each track may also stay unmatched, at one cost for all: that of the round's worst admissible pair (at the
        # Mahalanobis gate and the height cap, with the largest innovation covariance). A pair within the gates with
        # no rival is always taken, but the assignment no longer matches as many tracks as it can at any price: with
        # only the pairs to choose from, a tentative track beside a person made the tracks of a crowd each take their
        # neighbour's detection so that one more track was matched (validation sequence voxel_crossing_8, frame 16:
        # four tracks moved one person along). Not each track's own worst pair: an uncertain (coasting) track would
        # then pay most for staying unmatched and take the person's detection from the person's own track.
        n, m = cost.shape
        miss = cfg.gate_mahalanobis + (_HEIGHT_CAP if np.ndim(heights) else 0.0) + float(np.log(det[ok].max()))
        full = np.full((n, m + n), _FORBIDDEN)
        full[:, :m] = cost
        full[np.arange(n), m + np.arange(n)] = miss
        rows, cols = linear_sum_assignment(full)
        # a forbidden pair is never taken: the track's own unmatched column always costs less
        good = cols < m
        return tracks[rows[good]], cols[good]

    def _height_cost(self, tracks: np.ndarray, hz: np.ndarray) -> np.ndarray | float:
        """(n, m) the squared normalised height difference of ``tracks`` and detections of heights ``hz``, at most
        ``_HEIGHT_CAP`` (a detection cut off by the field of view, or a person sitting down, still matches); 0 where
        either height is not known."""
        cfg = self.cfg
        h = self._h[tracks]
        if cfg.height_noise <= 0 or not (np.isfinite(h).any() and np.isfinite(hz).any()):
            return 0.0
        return self._height_terms(h, self._hv[tracks], hz)

    def _height_terms(self, h: np.ndarray, hv: np.ndarray, hz: np.ndarray) -> np.ndarray:
        """(n, m) capped squared normalised differences of heights ``h`` (variances ``hv``) and ``hz``; 0 for NaN."""
        d2 = (hz[None, :] - h[:, None]) ** 2 / (hv[:, None] + self.cfg.height_noise**2)
        return np.where(np.isnan(d2), 0.0, np.minimum(d2, _HEIGHT_CAP))

    def _update_height(self, rows: np.ndarray, hz: np.ndarray) -> None:
        """Kalman update of the height estimate of tracks ``rows`` with detections of heights ``hz`` (NaN: none)."""
        has = np.isfinite(hz)
        if not has.any():
            return
        rows, hz = rows[has], hz[has]
        h, hv = self._h[rows], self._hv[rows]
        first = np.isnan(h)
        r2 = self.cfg.height_noise**2
        # an outlier (cut off at the image edge, a hand raised) moves the estimate by at most the cap's distance
        lim = np.sqrt(_HEIGHT_CAP * (hv + r2))
        dz = np.clip(hz - np.where(first, hz, h), -lim, lim)
        gain = hv / (hv + r2)
        self._h[rows] = np.where(first, hz, h + gain * dz)
        self._hv[rows] = np.where(first, r2, (1 - gain) * hv)

    def _birth(self, z: np.ndarray, sc: np.ndarray, r: np.ndarray, stamp: float, hz: np.ndarray) -> None:
        cfg = self.cfg
        x, P = kalman.initial_state(z, r, cfg.initial_speed_std)
        m = len(z)
        new = {"_x": x, "_P": P, "_id": np.full(m, -1, dtype=np.int64), "_hist": np.ones(m, dtype=np.int64),
               "_hits": np.ones(m, dtype=np.int64), "_frames": np.ones(m, dtype=np.int64),
               "_misses": np.zeros(m, dtype=np.int64), "_last": np.full(m, stamp), "_fed": np.full(m, stamp),
               "_anchor": z, "_travel": np.zeros(m), "_score": sc,
               "_high": np.where(sc >= cfg.static_score, stamp, np.nan), "_born": np.full(m, stamp), "_seen": z,
               "_h": hz.copy(), "_hv": np.full(m, cfg.height_noise**2), "_still_at": z, "_still_since": np.full(m, stamp),
               "_away": np.full(m, np.nan), "_stay_at": z, "_stay_since": np.full(m, stamp)}
        for name in _STATE:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))

    def _life_cycle(self, now: float) -> None:
        cfg = self.cfg
        window = _POPCOUNT[self._hist & ((1 << cfg.confirm_window) - 1)]
        tentative = self._id < 0
        long_high = now - self._high >= cfg.score_confirm_time  # NaN (not high): False, and no warning
        moved = (self._travel >= cfg.min_travel) | long_high
        # a track that takes up a lost person's id needs no travel of its own: that person's track had moved
        confirm = np.flatnonzero(tentative & (window >= cfg.confirm_hits) & (moved | (cfg.reid_time > 0)))
        continued = np.zeros(len(self._id), dtype=bool)  # coasting tracks whose id a new track took
        if len(confirm):
            fresh = self._reidentify(confirm, continued)
            fresh = fresh[moved[fresh]]  # the others wait for their travel
            # in birth order: ids follow the order tracks appeared
            self._id[fresh] = np.arange(self._next_id, self._next_id + len(fresh))
            self._next_id += len(fresh)
            tentative = self._id < 0
        std = _position_std(self._P)
        drop = (tentative & (self._frames >= cfg.confirm_window) & (window < cfg.confirm_hits)) | (
            std > cfg.max_std) | (~tentative & (now - self._fed > cfg.max_weak_time)) | continued
        if drop.any():
            keep = ~drop
            if cfg.reid_time > 0:
                gone = drop & ~tentative & ~continued
                self._lost = tuple(np.concatenate([a, b[gone]])
                                   for a, b in zip(self._lost, (self._id, self._seen, self._last, self._h, self._hv)))
            for name in _STATE:
                setattr(self, name, getattr(self, name)[keep])
            std = std[keep]
        if len(self._lost[0]):  # a lost track is kept while a track born within reid_time of its end may claim it
            last = self._lost[2]
            claim = (self._id < 0)[:, None] & self._continues(self._born, last)
            alive = (now - last <= cfg.reid_time) | claim.any(axis=0)
            self._lost = tuple(a[alive] for a in self._lost)
        self._std = std  # the position std of every track after this frame (tracks() reports by it)

    def _continues(self, born: np.ndarray, last: np.ndarray) -> np.ndarray:
        """(n, m): whether a track first detected at ``born[i]`` may continue one last detected at ``last[j]`` -- at
        most ``reid_time`` seconds later, and not before."""
        gap = born[:, None] - last[None, :]
        return (gap >= 0) & (gap <= self.cfg.reid_time)

    def _reidentify(self, confirm: np.ndarray, continued: np.ndarray) -> np.ndarray:
        """Give the tracks ``confirm`` (indices, being confirmed) the ids of the tracks they continue; returns those
        left for new ids, and marks in ``continued`` the coasting tracks so continued (the life cycle deletes them).

        A confirmed track whose last detection came at most ``reid_time`` seconds before a new track's first one,
        and none since -- deleted, or still coasting -- is continued by it when that first detection lies within
        ``reid_distance`` of where the old track was last detected (Hungarian on that distance when several
        compete); a coasting one is then deleted, the new one carrying its id.
        """
        cfg = self.cfg
        if cfg.reid_time <= 0:
            return confirm
        ids, seen, last, lh, lhv = self._lost
        coasting = np.flatnonzero((self._id >= 0) & (self._misses > 0))
        c_ids = np.concatenate([ids, self._id[coasting]])
        if not len(c_ids):
            return confirm
        c_seen = np.concatenate([seen, self._seen[coasting]])
        c_last = np.concatenate([last, self._last[coasting]])
        d = np.linalg.norm(self._anchor[confirm][:, None, :] - c_seen[None], axis=2)
        gap = np.maximum(self._born[confirm][:, None] - c_last[None, :], 0.0)  # s the person was lost
        ok = (d <= cfg.reid_distance + cfg.reid_speed * gap) & self._continues(self._born[confirm], c_last)
        if cfg.height_noise > 0:  # not someone of another height
            c_h = np.concatenate([lh, self._h[coasting]])
            c_hv = np.concatenate([lhv, self._hv[coasting]])
            ok &= (self._height_terms(c_h, c_hv, self._h[confirm]) < _HEIGHT_CAP).T
        if not ok.any():
            return confirm
        rows, cols = linear_sum_assignment(np.where(ok, d, _FORBIDDEN))
        good = ok[rows, cols]
        rows, cols = rows[good], cols[good]
        self._id[confirm[rows]] = c_ids[cols]
        lost = cols[cols < len(ids)]
        keep = np.ones(len(ids), dtype=bool)
        keep[lost] = False
        self._lost = tuple(a[keep] for a in self._lost)
        continued[coasting[cols[cols >= len(ids)] - len(ids)]] = True
        return np.delete(confirm, rows)

    # ------------------------------------------------------------------ reading the state
    def tracks(self, *, include_tentative: bool = False) -> list[Track]:
        """The tracks after the last frame: confirmed ones whose position std is at most ``report_std``, by id.

        With ``include_tentative`` also the tentative ones (id -1) and every confirmed one.
        """
        cfg = self.cfg
        if include_tentative:
            sel = np.arange(len(self._id))
        else:
            sel = np.flatnonzero((self._id >= 0) & (self._std <= cfg.report_std))
            sel = sel[np.argsort(self._id[sel], kind="stable")]
        if not len(sel):
            return []
        x = self._x[sel]  # a fresh array: the tracks' rows below are their own
        fixed, velocity = x[:, :2], x[:, 2:]
        local = (fixed - self._t) @ self._R  # fixed -> sensor frame: R' (p - t)
        stamp = self.last_stamp_ if self.last_stamp_ is not None else 0.0
        return [
            Track(*row) for row in zip(self._id[sel].tolist(), local, fixed, velocity, self._score[sel].tolist(),
                                       (stamp - self._born[sel]).tolist(), self._hits[sel].tolist(),
                                       self._misses[sel].tolist(), self._h[sel].tolist())
        ]

    def confirmed_positions(self) -> np.ndarray:
        """Fixed-frame positions (n, 2) of every confirmed track, coasting ones included."""
        return self._x[self._id >= 0, :2].copy()

    @property
    def n_tracks(self) -> int:
        """Tracks held, tentative ones included."""
        return int(len(self._id))
