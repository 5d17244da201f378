"""A multi-person tracker on the floor plane for any detector's output.

Each frame (:meth:`Tracker.update`):

1. the detections are moved into the fixed frame with the sensor pose (odometry, or the
   identity for a sensor that does not move);
2. every track is predicted to the frame's stamp (constant velocity, :mod:`lsn.tracking.kalman`);
3. association, Hungarian on the negative log-likelihood ``d^2 + ln det S`` (``d`` the
   Mahalanobis distance), gated by ``d^2`` and by a metric distance, in two rounds as
   ByteTrack does: first the detections scoring at least ``birth_score``, then the
   weaker ones for the tracks still unmatched (a weak detection continues a track but
   never starts one);
4. matched tracks are updated; a detection matched to nothing starts a tentative track.
   A detection on static clutter (:class:`~lsn.tracking.static.StaticMap`) takes no part in
   any of this unless it scores ``static_score``: a track drawn onto clutter starves and dies;
5. life cycle: a tentative track is confirmed, and given the next public id, once it was
   detected in ``confirm_hits`` of its last ``confirm_window`` frames *and* it has moved
   ``min_travel`` metres (or scores at least ``static_score``): what never moves is not a
   person (leg_tracker's rule). A tentative track that falls below M of N hits is dropped,
   a confirmed one after ``max_misses`` frames in a row without a detection.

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
from lsn.tracking import kalman

__all__ = ["Track", "Tracker", "TrackerConfig", "pose_2d"]

log = logging.getLogger(__name__)

_POPCOUNT = np.array([bin(i).count("1") for i in range(1 << 16)], dtype=np.int64)
_FORBIDDEN = 1e9


@dataclass(frozen=True)
class TrackerConfig:
    """The person tracker: motion model, association gates and track life cycle."""

    process_noise: float = field(2.0, description="spectral density q of the white acceleration noise (m^2/s^3)")
    measurement_noise: float = field(0.1, description="standard deviation of a detection's position (m)")
    initial_speed_std: float = field(1.0, description="standard deviation of a new track's unknown velocity (m/s)")
    gate_mahalanobis: float = field(13.8, description="largest squared Mahalanobis distance of a match (chi2, 2 dof, 99.9 %)")
    gate_distance: float = field(1.0, description="largest distance (m) between a predicted track and its detection")
    min_score: float = field(0.0, description="detections scoring less are ignored")
    birth_score: float = field(0.5, description="detections scoring at least this start tracks and are matched first; "
                               "weaker ones only continue tracks")
    confirm_hits: int = field(3, description="M: detections in the last N frames that confirm a track")
    confirm_window: int = field(5, description="N: the window (frames) of the M-of-N confirmation, at most 16")
    min_travel: float = field(0.5, description="a track is confirmed only after moving this far (m) from where it "
                              "started (or off static clutter)")
    static_score: float = field(0.9, description="a track whose smoothed score reaches this is confirmed without moving; "
                                "a detection this strong starts a track even on static clutter")
    max_misses: int = field(10, description="a confirmed track is deleted after this many frames in a row without a detection")
    report_misses: int = field(2, description="confirmed tracks are reported while they have missed at most this many frames")
    score_smoothing: float = field(0.3, description="weight of a new detection's score in the track's running score")

    def __post_init__(self) -> None:
        if not (self.process_noise > 0 and self.measurement_noise > 0 and self.initial_speed_std > 0):
            raise InputError("TrackerConfig: process_noise, measurement_noise and initial_speed_std must be > 0")
        if not (self.gate_mahalanobis > 0 and self.gate_distance > 0):
            raise InputError("TrackerConfig: gate_mahalanobis and gate_distance must be > 0")
        if not 1 <= self.confirm_hits <= self.confirm_window <= 16:
            raise InputError(f"TrackerConfig: need 1 <= confirm_hits <= confirm_window <= 16, got "
                             f"{self.confirm_hits}, {self.confirm_window}")
        if self.max_misses < 0 or not 0 <= self.report_misses <= self.max_misses:
            raise InputError("TrackerConfig: need 0 <= report_misses <= max_misses")
        if self.min_travel < 0:
            raise InputError(f"TrackerConfig.min_travel must be >= 0, got {self.min_travel}")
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
    """

    id: int
    position: np.ndarray
    fixed_position: np.ndarray
    velocity: np.ndarray
    score: float
    age: float
    hits: int
    misses: int

    def to_json(self, decimals: int = 4) -> dict[str, Any]:
        """``{"id", "position", "fixed_position", "velocity", "score", "age"}`` (the CLI's JSON form)."""
        return {
            "id": int(self.id),
            "position": np.round(self.position, decimals).tolist(),
            "fixed_position": np.round(self.fixed_position, decimals).tolist(),
            "velocity": np.round(self.velocity, decimals).tolist(),
            "score": round(float(self.score), decimals),
            "age": round(float(self.age), 3),
        }


def pose_2d(pose: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (2, 2) and translation (2,) of a sensor -> fixed pose on the floor plane.

    Parameters
    ----------
    pose : ndarray of shape (3,) ``(x, y, yaw)``, (3, 3) homogeneous 2D, or (4, 4) 3D; None: the identity
        A 4x4 pose keeps its x, y rows and columns (the sensor's floor plane is the fixed frame's).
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
        return p[:2, :2].copy(), p[:2, 3].copy()
    raise InputError(f"sensor_pose must be (x, y, yaw), a 3x3 or a 4x4 matrix, got shape {p.shape}")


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

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config
        self.reset()

    @property
    def cfg(self) -> TrackerConfig:
        """The config in use (the default when none was given)."""
        return self.config if self.config is not None else TrackerConfig()

    def reset(self) -> Tracker:
        """Forget every track (the next id is 1 again); returns self."""
        self._x = np.zeros((0, 4))
        self._P = np.zeros((0, 4, 4))
        self._id = np.zeros(0, dtype=np.int64)  # -1 while tentative
        self._hist = np.zeros(0, dtype=np.int64)  # bit k: detected k frames ago
        self._hits = np.zeros(0, dtype=np.int64)
        self._frames = np.zeros(0, dtype=np.int64)  # frames since birth
        self._misses = np.zeros(0, dtype=np.int64)
        self._anchor = np.zeros((0, 2))
        self._travel = np.zeros(0)
        self._score = np.zeros(0)
        self._born = np.zeros(0)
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
            Detections on static clutter (:meth:`StaticMap.is_static`, fixed frame): unless they score
            ``static_score`` they neither start nor continue a track.

        Returns
        -------
        list of Track
            The confirmed tracks that missed at most ``report_misses`` frames, by id.
        """
        cfg = self.cfg
        z = np.asarray(detections_xy, dtype=np.float64).reshape(-1, 2)
        k = z.shape[0]
        sc = np.ones(k) if scores is None else np.asarray(scores, dtype=np.float64).reshape(-1)
        r = np.full(k, cfg.measurement_noise) if noise is None else np.asarray(noise, dtype=np.float64).reshape(-1)
        st = np.zeros(k, dtype=bool) if static is None else np.asarray(static, dtype=bool).reshape(-1)
        if sc.shape[0] != k or r.shape[0] != k or st.shape[0] != k:
            raise InputError(f"Tracker.update: {k} detections but {sc.shape[0]} scores, {r.shape[0]} noises, "
                             f"{st.shape[0]} static flags")
        if not (np.isfinite(z).all() and np.isfinite(sc).all() and np.all(r > 0)):
            raise InputError("Tracker.update: detections and scores must be finite, noise > 0")
        if not np.isfinite(stamp):
            raise InputError(f"Tracker.update: stamp must be finite, got {stamp}")
        self._R, self._t = pose_2d(sensor_pose)
        zf = z @ self._R.T + self._t
        keep = sc >= cfg.min_score
        zf, sc, r, st = zf[keep], sc[keep], r[keep], st[keep]
        # Step 1: predict every track to this stamp.
        dt = 0.0 if self.last_stamp_ is None else max(0.0, float(stamp) - self.last_stamp_)
        self._x, self._P = kalman.predict(self._x, self._P, dt, cfg.process_noise)
        # Step 2: associate, strong detections first, then weak ones for the tracks left; a detection on
        # static clutter feeds no track (unless it scores static_score), so a track pulled onto clutter dies.
        n = self._x.shape[0]
        det_of = np.full(n, -1, dtype=np.int64)
        usable = ~st | (sc >= cfg.static_score)
        strong = sc >= cfg.birth_score
        free_tracks = np.arange(n)
        for pool in (np.flatnonzero(strong & usable), np.flatnonzero(~strong & usable)):
            if not len(pool) or not len(free_tracks):
                continue
            ti, dj = self._associate(free_tracks, zf[pool], r[pool])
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
        self._hist = ((self._hist << 1) | matched) & 0xFFFF
        self._hits += matched
        self._misses = np.where(matched, 0, self._misses + 1)
        self._frames += 1
        moved = np.hypot(*(self._x[:, :2] - self._anchor).T) if n else np.zeros(0)
        self._travel = np.maximum(self._travel, moved)
        # Step 4: births from the strong detections nobody took (not on static clutter).
        used = np.zeros(len(zf), dtype=bool)
        used[det_of[matched]] = True
        born = np.flatnonzero(~used & strong & usable)
        if len(born):
            self._birth(zf[born], sc[born], r[born], float(stamp))
        # Step 5: life cycle.
        self._life_cycle()
        self.last_stamp_ = float(stamp) if self.last_stamp_ is None else max(self.last_stamp_, float(stamp))
        self.frames_ += 1
        return self.tracks()

    def _associate(self, tracks: np.ndarray, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hungarian matching of ``tracks`` (indices) to detections ``z`` (m, 2) within the gates."""
        cfg = self.cfg
        P = self._P[tracks]
        d = z[None, :, :] - self._x[tracks, None, :2]  # (n, m, 2)
        r2 = r[None, :] ** 2
        sxx = P[:, 0, 0][:, None] + r2
        syy = P[:, 1, 1][:, None] + r2
        sxy = np.broadcast_to(P[:, 0, 1][:, None], sxx.shape)
        det = sxx * syy - sxy * sxy
        m2 = (syy * d[..., 0] ** 2 - 2 * sxy * d[..., 0] * d[..., 1] + sxx * d[..., 1] ** 2) / det
        ok = (m2 <= cfg.gate_mahalanobis) & ((d**2).sum(axis=2) <= cfg.gate_distance**2)
        if not ok.any():
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        cost = np.where(ok, m2 + np.log(det), _FORBIDDEN)
        rows, cols = linear_sum_assignment(cost)
        good = ok[rows, cols]
        return tracks[rows[good]], cols[good]

    def _birth(self, z: np.ndarray, sc: np.ndarray, r: np.ndarray, stamp: float) -> None:
        cfg = self.cfg
        x, P = kalman.initial_state(z, r, cfg.initial_speed_std)
        m = len(z)
        self._x = np.concatenate([self._x, x])
        self._P = np.concatenate([self._P, P])
        self._id = np.concatenate([self._id, np.full(m, -1, dtype=np.int64)])
        self._hist = np.concatenate([self._hist, np.ones(m, dtype=np.int64)])
        self._hits = np.concatenate([self._hits, np.ones(m, dtype=np.int64)])
        self._frames = np.concatenate([self._frames, np.ones(m, dtype=np.int64)])
        self._misses = np.concatenate([self._misses, np.zeros(m, dtype=np.int64)])
        self._anchor = np.concatenate([self._anchor, z])
        self._travel = np.concatenate([self._travel, np.zeros(m)])
        self._score = np.concatenate([self._score, sc])
        self._born = np.concatenate([self._born, np.full(m, stamp)])

    def _life_cycle(self) -> None:
        cfg = self.cfg
        window = _POPCOUNT[self._hist & ((1 << cfg.confirm_window) - 1)]
        tentative = self._id < 0
        confirm = tentative & (window >= cfg.confirm_hits) & (
            (self._travel >= cfg.min_travel) | (self._score >= cfg.static_score))
        for i in np.flatnonzero(confirm):  # in birth order: ids follow the order tracks appeared
            self._id[i] = self._next_id
            self._next_id += 1
        tentative &= ~confirm
        drop = (tentative & (self._frames >= cfg.confirm_window) & (window < cfg.confirm_hits)) | (
            self._misses > cfg.max_misses)
        if drop.any():
            keep = ~drop
            for name in ("_x", "_P", "_id", "_hist", "_hits", "_frames", "_misses", "_anchor", "_travel", "_score",
                         "_born"):
                setattr(self, name, getattr(self, name)[keep])

    # ------------------------------------------------------------------ reading the state
    def tracks(self, *, include_tentative: bool = False) -> list[Track]:
        """The tracks after the last frame: confirmed ones that missed at most ``report_misses`` frames, by id.

        With ``include_tentative`` also the tentative ones (id -1) and every confirmed one.
        """
        cfg = self.cfg
        if include_tentative:
            sel = np.arange(len(self._id))
        else:
            sel = np.flatnonzero((self._id >= 0) & (self._misses <= cfg.report_misses))
            sel = sel[np.argsort(self._id[sel], kind="stable")]
        if not len(sel):
            return []
        fixed = self._x[sel, :2]
        local = (fixed - self._t) @ self._R  # fixed -> sensor frame: R' (p - t)
        stamp = self.last_stamp_ if self.last_stamp_ is not None else 0.0
        return [
            Track(int(self._id[i]), local[j].copy(), fixed[j].copy(), self._x[i, 2:].copy(), float(self._score[i]),
                  stamp - float(self._born[i]), int(self._hits[i]), int(self._misses[i]))
            for j, i in enumerate(sel)
        ]

    def confirmed_positions(self) -> np.ndarray:
        """Fixed-frame positions (n, 2) of every confirmed track, coasting ones included."""
        return self._x[self._id >= 0, :2].copy()

    @property
    def n_tracks(self) -> int:
        """Tracks held, tentative ones included."""
        return int(len(self._id))
