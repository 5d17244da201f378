"""What never moves in front of a fixed sensor: a per-pixel (per-beam) range background over a sequence.

A camera or laser scanner that stays put sees its static clutter (monitors, PC towers, coat
stands, plants; chair and table legs at the scan plane) at the same place in every frame. A
detector that takes one of them for a person does so again and again, and a single frame cannot
tell it from a person standing there; the sequence can: a person came from somewhere, so where
they stand the sensor saw something farther (the floor, the wall behind them) before, while behind
a monitor it never saw anything.

:class:`StaticBackground` keeps, per pixel of the organised cloud (every ``pixel_stride``-th row
and column; for an unorganised cloud, per point index while the point count stays the same: a
laser scan's beams, see :meth:`lsn.laser.LaserLegDetector.static_background`), the
*farthest surface seen there consistently*: its mean depth (the range of the point, its distance
from the sensor) and in how many frames it was seen (within ``tolerance`` =
``tol_const + tol_quad * depth^2``, the depth noise). A reading nearer
than it is foreground and leaves it alone; a reading farther replaces it (what was there has
moved: it starts counting again); a missing reading counts neither way. A pixel is *static*
while its reading matches a surface seen in at least ``min_frames`` frames and, with frame stamps,
for at least ``min_seconds`` since the surface (re)started (a scanner at 40 Hz sees 10 frames in a
quarter of a second, in which a person who stopped in front of a robot that stopped too is no
different from a chair).

:meth:`StaticBackground.filter` judges each detection by the points of the frame ``height`` m
above the floor within ``radius`` of its floor position: when at least ``min_static_share`` of
them are static, it stands on what never moved and is dropped, unless its score is at least
``keep_score``. A person who walked in is never static where they stand (the camera saw past
them before), however long they then stand still; one who stood still from the first frame on
is, and is kept only with a high score.

The model belongs to one camera pose: when the pose it is given moves by more than
``move_tolerance`` m or ``turn_tolerance`` deg, or when more than ``max_changed_share`` of the
static pixels see farther than their surface at once (the camera turned about the vertical, which
leaves its floor plane as it was; a person close in front of the camera only hides surfaces and
does not count), it starts again, so a moving camera gets no suppression until it has stood
still for ``min_frames`` frames.

Examples
--------
>>> tracker, background = detector.floor_tracker(), StaticBackground()      # doctest: +SKIP
>>> for cloud in clouds:                                                     # doctest: +SKIP
...     people = detector.detect(cloud, floor_tracker=tracker, background=background)
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from lsn.config import field
from lsn.errors import InputError, NotFittedError
from lsn.geometry import validate_pose

log = logging.getLogger(__name__)

__all__ = ["BackgroundConfig", "StaticBackground"]

D = TypeVar("D")


@dataclass(frozen=True)
class BackgroundConfig:
    """Settings of the static background model (:class:`StaticBackground`)."""

    pixel_stride: int = field(2, description="use every n-th row and column of an organised cloud")
    tol_const: float = field(0.03, description="depth tolerance of 'the same surface': constant term (m)")
    tol_quad: float = field(0.006, description="... and coefficient of depth squared (1/m; 3 sigma of a Kinect v1)")
    min_frames: int = field(10, description="frames a surface must be seen at a pixel before it is static there")
    min_seconds: float = field(0.0, description="... and for at least this long (s; the frames' stamps) since it was "
                               "first seen")
    max_count: int = field(50, description="the surface's depth is a running mean over at most this many frames")
    height: tuple[float, float] = field((0.2, 2.2), description="heights above the floor of the points that judge a detection (m)")
    radius: float = field(0.3, description="points within this floor distance of a detection's floor position judge it (m)")
    min_static_share: float = field(0.6, description="a detection is static when at least this share of its points is")
    keep_score: float = field(0.97, description="a static detection with at least this score is kept")
    move_tolerance: float = field(0.1, description="the model restarts when the camera pose moves farther than this (m)")
    turn_tolerance: float = field(3.0, description="... or turns more than this (deg)")
    max_changed_share: float = field(0.3, description="... or more than this share of the static pixels sees farther at once")
    still_share: float = field(0.5, description="the sensor is still (still_) while at least this share of a frame's "
                               "points seen in the height band lies on static surfaces")
    still_min_score: float | None = field(
        None, description="while the sensor is still, people down to this score are reported: static clutter is "
        "dropped there, so a lower threshold costs few false people (read by LaserLegDetector.detect_batch; None: the "
        "detector's own threshold)")

    def __post_init__(self) -> None:
        if self.pixel_stride < 1 or self.min_frames < 1 or self.max_count < self.min_frames:
            raise InputError("BackgroundConfig: need pixel_stride >= 1 and 1 <= min_frames <= max_count")
        if self.tol_const <= 0 or self.tol_quad < 0:
            raise InputError(f"BackgroundConfig: need tol_const > 0, tol_quad >= 0, got {self.tol_const}, {self.tol_quad}")
        if not 0 <= self.height[0] < self.height[1]:
            raise InputError(f"BackgroundConfig.height must be 0 <= low < high, got {self.height}")
        if self.still_min_score is not None and not 0.0 <= self.still_min_score <= 1.0:
            raise InputError(f"BackgroundConfig.still_min_score must lie in [0, 1] or be None, got {self.still_min_score}")
        for name in ("min_static_share", "max_changed_share", "still_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"BackgroundConfig.{name} must lie in [0, 1], got {getattr(self, name)}")
        if not 0.0 <= self.min_seconds < math.inf:
            raise InputError(f"BackgroundConfig.min_seconds must be finite and >= 0, got {self.min_seconds}")
        if self.radius <= 0 or self.move_tolerance < 0 or self.turn_tolerance < 0:
            raise InputError("BackgroundConfig: radius must be > 0 and the tolerances >= 0")


class StaticBackground:
    """The farthest consistent surface per pixel of a fixed camera, and the detections standing on it.

    Parameters
    ----------
    config : BackgroundConfig

    Attributes
    ----------
    depth_ : ndarray of shape (n_pixels,) float
        Range (m, distance from the sensor) of the farthest surface seen consistently at each pixel (NaN: none yet).
    count_ : ndarray of shape (n_pixels,) int
        Frames it was seen in (capped at ``max_count``).
    since_ : ndarray of shape (n_pixels,) float
        Stamp of the frame the surface was first seen in (NaN: none yet, or frames without stamps).
    pose_ : ndarray of shape (4, 4) or None
        The sensor-to-floor pose the model was built at (None: clouds given in the floor frame).
    n_frames_ : int
        Frames since the model (re)started.
    n_resets_ : int
        Restarts after the camera moved (the first frame not counted).
    n_suppressed_ : int
        Detections :meth:`filter` dropped, all frames together.
    still_ : bool
        Whether the sensor was still at the last :meth:`update`: at least ``still_share`` of its points seen in the
        height band lay on static surfaces (a moving sensor's never do, for ``min_frames`` and ``min_seconds``).
    """

    def __init__(self, config: BackgroundConfig = BackgroundConfig()) -> None:
        self.config = config

    def reset(self) -> StaticBackground:
        """Forget the surfaces (the next :meth:`update` starts again); the counters stay. Returns ``self``."""
        for name in ("depth_", "count_", "since_", "pose_", "n_frames_", "_shape", "_static", "_floor", "_stamp", "still_"):
            vars(self).pop(name, None)
        return self

    def _moved(self, pose: np.ndarray) -> bool:
        c = self.config
        if np.linalg.norm(pose[:3, 3] - self.pose_[:3, 3]) > c.move_tolerance:
            return True
        r = self.pose_[:3, :3].T @ pose[:3, :3]
        angle = math.degrees(math.acos(float(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))
        return angle > c.turn_tolerance

    def _restart(self, why: str) -> None:
        log.info("static background: %s; starting again", why)
        self.reset()
        self.n_resets_ += 1

    def update(self, cloud: np.ndarray, pose: np.ndarray | None, stamp: float | None = None) -> StaticBackground:
        """Add one frame: sensor-frame ``cloud`` of shape (h, w, 3) or (n, 3) (NaN allowed) seen at ``pose`` (None: the
        sensor frame is the floor frame, as a laser scan's beams at z = 0) and time ``stamp`` (s; needed with
        ``min_seconds`` > 0, a stamp before the last one counts as the last one); returns ``self``.

        Raises
        ------
        InputError
            ``cloud`` is not (h, w, 3) or (n, 3); ``pose`` is not a rigid 4x4 transform; ``stamp`` is not finite, or
            missing while ``min_seconds`` > 0.
        """
        c = self.config
        if pose is not None:
            pose = validate_pose(pose, "StaticBackground pose")
        if stamp is None:
            if c.min_seconds > 0:
                raise InputError(f"StaticBackground.update: min_seconds is {c.min_seconds:g} s, so each frame needs its stamp")
        elif not math.isfinite(stamp):
            raise InputError(f"StaticBackground.update: stamp must be finite, got {stamp}")
        p = np.asarray(cloud)
        shape = p.shape
        if p.ndim == 3 and p.shape[2] == 3:
            p = p[:: c.pixel_stride, :: c.pixel_stride].reshape(-1, 3)
        elif not (p.ndim == 2 and p.shape[1] == 3):
            raise InputError(f"StaticBackground.update: cloud must be (h, w, 3) or (n, 3), got {shape}")
        p = np.asarray(p, dtype=np.float64)
        vars(self).setdefault("n_resets_", 0)
        vars(self).setdefault("n_suppressed_", 0)
        if "pose_" in vars(self):
            if shape != self._shape:
                self._restart(f"the cloud's shape changed from {self._shape} to {shape}")
            elif (pose is None) != (self.pose_ is None) or (pose is not None and self._moved(pose)):
                self._restart("the camera moved")
        if "pose_" not in vars(self):
            self.pose_, self._shape, self.n_frames_ = None if pose is None else pose.copy(), shape, 0
            self.depth_ = np.full(len(p), np.nan)
            self.count_ = np.zeros(len(p), dtype=np.int64)
            self.since_ = np.full(len(p), np.nan)
        now = math.nan if stamp is None else max(float(stamp), vars(self).get("_stamp", -math.inf))
        self._stamp = now
        with np.errstate(invalid="ignore"):
            d = np.sqrt(np.einsum("ij,ij->i", p, p))
            seen = np.isfinite(d) & (d > 0)
            tol = c.tol_const + c.tol_quad * d * d
            diff = d - self.depth_
            same = seen & (np.abs(diff) <= tol)
            farther = seen & ~same & ~(diff < 0)  # farther than the surface, or no surface yet
        established = self.count_ >= c.min_frames
        n_est = int(np.count_nonzero(established & seen))
        if self.n_frames_ >= c.min_frames and n_est:
            # only readings beyond the surface count: a person close to the camera hides surfaces, a turn removes them
            changed = float(np.count_nonzero(established & farther)) / n_est
            if changed > c.max_changed_share:
                self._restart(f"{100 * changed:.0f} % of the static pixels now see farther: the view changed")
                return self.update(cloud, pose, stamp)
        k = np.minimum(self.count_[same], c.max_count - 1)
        self.depth_[same] += diff[same] / (k + 1)
        self.count_[same] = k + 1
        self.depth_[farther] = d[farther]
        self.count_[farther] = 1
        self.since_[farther] = now
        self.n_frames_ += 1
        # this frame's points above the floor, and which of them are on static surfaces
        # (column by column: a (n, 3) @ (3, 3) product goes through BLAS, 30 ms on a busy machine)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        if pose is None:
            with np.errstate(invalid="ignore"):
                band = np.flatnonzero(seen & (z >= c.height[0]) & (z <= c.height[1]))
            self._floor = p[band, :2]
        else:
            r, t = pose[:3, :3], pose[:3, 3]
            with np.errstate(invalid="ignore"):
                height = r[2, 0] * x + r[2, 1] * y + r[2, 2] * z + t[2]
                band = np.flatnonzero(seen & (height >= c.height[0]) & (height <= c.height[1]))
            xb, yb, zb = x[band], y[band], z[band]
            self._floor = np.stack([r[0, 0] * xb + r[0, 1] * yb + r[0, 2] * zb + t[0],
                                    r[1, 0] * xb + r[1, 1] * yb + r[1, 2] * zb + t[1]], axis=1)
        static = same & (self.count_ >= c.min_frames)
        if c.min_seconds > 0:
            with np.errstate(invalid="ignore"):
                static &= now - self.since_ >= c.min_seconds
        self._static = static[band]
        self.still_ = bool(len(band)) and np.count_nonzero(self._static) >= c.still_share * len(band)
        return self

    def is_static(self, floor_xy: np.ndarray) -> np.ndarray:
        """Whether candidates at floor-frame ``floor_xy`` of shape (k, 2) stand on static surfaces, (k,) bool.

        The last :meth:`update`'s points ``height`` above the floor within ``radius`` of each
        position judge it: static when at least ``min_static_share`` of them are on static surfaces.
        """
        if "_floor" not in vars(self):
            raise NotFittedError("StaticBackground: call update() first")
        xy = np.asarray(floor_xy, dtype=np.float64).reshape(-1, 2)
        out = np.zeros(len(xy), dtype=bool)
        c = self.config
        fx = self._floor[:, 0]
        for a, q in enumerate(xy):
            strip = np.flatnonzero(np.abs(fx - q[0]) <= c.radius)  # a cheap strip first, then the disc
            d = self._floor[strip] - q
            near = strip[np.einsum("ij,ij->i", d, d) <= c.radius**2]
            out[a] = len(near) > 0 and np.count_nonzero(self._static[near]) >= c.min_static_share * len(near)
        return out

    def keep(self, floor_xy: np.ndarray, scores: np.ndarray) -> np.ndarray:
        """Which candidates at floor-frame ``floor_xy`` (k, 2) with ``scores`` (k,) stay, (k,) bool: those not on
        static surfaces (:meth:`is_static`) and those scoring at least ``keep_score``; counts the others in
        ``n_suppressed_``."""
        scores = np.asarray(scores, dtype=np.float64).reshape(-1)
        if not len(scores):
            return np.zeros(0, dtype=bool)
        keep = ~self.is_static(floor_xy) | (scores >= self.config.keep_score)
        self.n_suppressed_ += int(np.count_nonzero(~keep))
        return keep

    def filter(self, detections: Sequence[D]) -> list[D]:
        """The detections (with ``floor_position`` and ``score``) that do not stand on static cells, or score ``keep_score``."""
        if not detections:
            return list(detections)
        pos = np.array([np.asarray(d.floor_position)[:2] for d in detections])  # type: ignore[attr-defined]
        keep = self.keep(pos, np.array([d.score for d in detections]))  # type: ignore[attr-defined]
        return [d for d, k in zip(detections, keep) if k]

    def __call__(self, cloud: np.ndarray, pose: np.ndarray | None, detections: Sequence[Any], stamp: float | None = None
                 ) -> list[Any]:
        """:meth:`update` with the frame, then :meth:`filter` its detections."""
        return self.update(cloud, pose, stamp).filter(detections)
