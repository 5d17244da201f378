"""What never moves in front of a fixed camera: a floor-grid occupancy model over a sequence.

A camera that stays put sees its static clutter (monitors, PC towers, coat stands, plants) at
the same place in every frame. A detector that takes one of them for a person does so again and
again, and a single frame cannot tell it from a person standing there; the sequence can: a person
came from somewhere, so the floor where they stand was seen free before, while the floor under a
monitor's desk never was.

:class:`StaticBackground` keeps, per cell of a floor grid (``cell`` m, floor frame, within
``max_range`` of the camera), how often the cell was seen *occupied* (at least ``min_points``
points ``height`` m above the floor in it) and how often seen *free* (floor points in it and
nothing above). A cell hidden in a frame (no point in it) counts neither way. A cell is
*static* once it was seen occupied in at least ``min_frames`` frames and free in at most
``max_free_fraction`` of the frames it was seen at all. :meth:`StaticBackground.filter` drops a
detection whose occupied cells within ``radius`` of its floor position are mostly
(``min_static_share``) static, unless its score is at least ``keep_score``.

The grid lives in the floor frame of the pose each frame is given (:func:`lsn.rgbd.floor.pose_from_plane`:
origin under the camera). When that pose moves by more than ``move_tolerance`` m or
``turn_tolerance`` deg, or when many static cells are suddenly seen free (the camera turned about
the vertical, which leaves its floor plane as it was), the model starts again: a moving camera
gets no suppression until it has stood still for ``min_frames`` frames.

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

    cell: float = field(0.1, description="floor-grid cell size (m)")
    max_range: float = field(8.0, description="cells within this floor distance of the camera (m)")
    height: tuple[float, float] = field((0.25, 2.2), description="heights above the floor whose points make a cell occupied (m)")
    floor_band: float = field(0.08, description="points at most this high make a cell seen free, if nothing is above (m)")
    min_points: int = field(3, description="points (after pixel_stride) in the height band for a cell to be occupied")
    pixel_stride: int = field(2, description="use every n-th row and column of an organised cloud")
    min_frames: int = field(10, description="frames a cell must be seen occupied before it can be static")
    max_free_fraction: float = field(0.05, description="a static cell was seen free in at most this share of the frames it was seen")
    radius: float = field(0.2, description="cells within this distance of a detection's floor position judge it (m)")
    min_static_share: float = field(0.6, description="a detection is static when at least this share of its occupied cells is")
    keep_score: float = field(0.9, description="a static detection with at least this score is kept")
    move_tolerance: float = field(0.1, description="the model restarts when the camera pose moves farther than this (m)")
    turn_tolerance: float = field(3.0, description="... or turns more than this (deg)")
    max_changed_share: float = field(0.3, description="... or more than this share of the static cells is seen free in one frame")

    def __post_init__(self) -> None:
        if not (self.cell > 0 and self.max_range > self.cell):
            raise InputError(f"BackgroundConfig: need 0 < cell < max_range, got cell={self.cell}, max_range={self.max_range}")
        if not (0 <= self.height[0] < self.height[1]) or not (0 < self.floor_band < self.height[0] or self.height[0] == 0):
            raise InputError(f"BackgroundConfig: need 0 < floor_band < height[0] < height[1], got {self.floor_band}, {self.height}")
        if self.min_points < 1 or self.pixel_stride < 1 or self.min_frames < 1:
            raise InputError("BackgroundConfig: min_points, pixel_stride and min_frames must be >= 1")
        for name in ("max_free_fraction", "min_static_share", "max_changed_share"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"BackgroundConfig.{name} must lie in [0, 1], got {getattr(self, name)}")
        if self.radius < 0 or self.move_tolerance < 0 or self.turn_tolerance < 0:
            raise InputError("BackgroundConfig: radius and the tolerances must be >= 0")


class StaticBackground:
    """Floor cells that stay occupied over a fixed camera's frames, and the detections standing on them.

    Parameters
    ----------
    config : BackgroundConfig

    Attributes
    ----------
    occupied_, free_ : ndarray of shape (n, n) int
        Frames in which each cell was seen occupied, and seen free (grid centred under the camera).
    pose_ : ndarray of shape (4, 4)
        The sensor-to-floor pose the grid was built at.
    n_frames_ : int
        Frames since the model (re)started.
    n_resets_ : int
        Restarts after the camera moved (the first frame not counted).
    n_suppressed_ : int
        Detections :meth:`filter` dropped, all frames together.
    """

    def __init__(self, config: BackgroundConfig = BackgroundConfig()) -> None:
        self.config = config

    @property
    def _size(self) -> int:
        return 2 * int(math.ceil(self.config.max_range / self.config.cell))

    def reset(self) -> StaticBackground:
        """Forget everything (the next :meth:`update` starts a new grid); returns ``self``."""
        for name in ("occupied_", "free_", "pose_", "n_frames_", "_now_occupied", "_now_free"):
            vars(self).pop(name, None)
        return self

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat cell index of floor-frame (x, y) relative to the camera, and whether it lies on the grid."""
        c, n = self.config.cell, self._size
        ij = np.floor((xy - self.pose_[:2, 3]) / c).astype(np.int64) + n // 2
        ok = (ij >= 0).all(axis=1) & (ij < n).all(axis=1)
        return ij[:, 0] * n + ij[:, 1], ok

    def _moved(self, pose: np.ndarray) -> bool:
        c = self.config
        if np.linalg.norm(pose[:3, 3] - self.pose_[:3, 3]) > c.move_tolerance:
            return True
        r = self.pose_[:3, :3].T @ pose[:3, :3]
        angle = math.degrees(math.acos(float(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))))
        return angle > c.turn_tolerance

    def update(self, cloud: np.ndarray, pose: np.ndarray) -> StaticBackground:
        """Add one frame: sensor-frame ``cloud`` of shape (h, w, 3) or (n, 3) (NaN allowed) seen at ``pose``; returns ``self``.

        Raises
        ------
        InputError
            ``cloud`` is not (h, w, 3) or (n, 3); ``pose`` is not a rigid 4x4 transform.
        """
        c = self.config
        pose = validate_pose(pose, "StaticBackground pose")
        p = np.asarray(cloud)
        if p.ndim == 3 and p.shape[2] == 3:
            p = p[:: c.pixel_stride, :: c.pixel_stride].reshape(-1, 3)
        elif not (p.ndim == 2 and p.shape[1] == 3):
            raise InputError(f"StaticBackground.update: cloud must be (h, w, 3) or (n, 3), got {p.shape}")
        with np.errstate(invalid="ignore"):
            p = p[np.isfinite(p).all(axis=1)].astype(np.float64, copy=False)
        f = p @ pose[:3, :3].T + pose[:3, 3]
        if "pose_" in vars(self) and self._moved(pose):
            log.info("static background: the camera moved; starting again")
            self.reset()
            self.n_resets_ = vars(self).get("n_resets_", 0) + 1
        if "pose_" not in vars(self):
            self.pose_ = pose.copy()
            n = self._size
            self.occupied_ = np.zeros(n * n, dtype=np.int64)
            self.free_ = np.zeros(n * n, dtype=np.int64)
            self.n_frames_ = 0
            vars(self).setdefault("n_resets_", 0)
            vars(self).setdefault("n_suppressed_", 0)
        idx, ok = self._cells(f[:, :2])
        z = f[:, 2]
        high = ok & (z >= c.height[0]) & (z <= c.height[1])
        low = ok & (np.abs(z) <= c.floor_band)
        size = len(self.occupied_)
        occupied = np.bincount(idx[high], minlength=size) >= c.min_points
        free = (np.bincount(idx[low], minlength=size) > 0) & (np.bincount(idx[high], minlength=size) == 0)
        static = self.static_cells()
        if self.n_frames_ >= c.min_frames and static.any():
            changed = float(np.count_nonzero(free & static)) / float(np.count_nonzero(static))
            if changed > c.max_changed_share:
                log.info("static background: %.0f %% of the static cells seen free; the view changed, starting again",
                         100 * changed)
                self.reset()
                self.n_resets_ += 1
                return self.update(cloud, pose)
        self.occupied_ += occupied
        self.free_ += free
        self.n_frames_ += 1
        self._now_occupied = occupied
        return self

    def static_cells(self) -> np.ndarray:
        """Whether each cell is static, flat (n * n,) bool (:attr:`occupied_` reshaped: ``(n, n)``, x rows)."""
        if "occupied_" not in vars(self):
            raise NotFittedError("StaticBackground: call update() first")
        c = self.config
        seen = self.occupied_ + self.free_
        return (self.occupied_ >= c.min_frames) & (self.free_ <= c.max_free_fraction * seen)

    def is_static(self, floor_xy: np.ndarray) -> np.ndarray:
        """Whether candidates at floor-frame ``floor_xy`` of shape (k, 2) stand on static cells, (k,) bool.

        The cells within ``radius`` of each position that the last :meth:`update` saw occupied
        judge it: static when at least ``min_static_share`` of them are static cells.
        """
        xy = np.asarray(floor_xy, dtype=np.float64).reshape(-1, 2)
        static = self.static_cells()
        c = self.config
        k = int(math.ceil(c.radius / c.cell))
        offsets = np.array([(i, j) for i in range(-k, k + 1) for j in range(-k, k + 1)
                            if math.hypot(i, j) * c.cell <= c.radius + 1e-9], dtype=np.float64) * c.cell
        out = np.zeros(len(xy), dtype=bool)
        for a, q in enumerate(xy):
            idx, ok = self._cells(q + offsets)
            idx = idx[ok]
            occ = idx[self._now_occupied[idx]]
            out[a] = len(occ) > 0 and np.count_nonzero(static[occ]) >= c.min_static_share * len(occ)
        return out

    def filter(self, detections: Sequence[D]) -> list[D]:
        """The detections (with ``floor_position`` and ``score``) that do not stand on static cells, or score ``keep_score``."""
        if not detections:
            return list(detections)
        pos = np.array([np.asarray(d.floor_position)[:2] for d in detections])  # type: ignore[attr-defined]
        static = self.is_static(pos)
        keep = [d for d, s in zip(detections, static) if not s or d.score >= self.config.keep_score]  # type: ignore[attr-defined]
        self.n_suppressed_ += len(detections) - len(keep)
        return keep

    def __call__(self, cloud: np.ndarray, pose: np.ndarray, detections: Sequence[Any]) -> list[Any]:
        """:meth:`update` with the frame, then :meth:`filter` its detections."""
        return self.update(cloud, pose).filter(detections)
