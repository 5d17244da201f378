"""Static clutter: an occupancy map of the points that belong to no tracked person.

leg_tracker keeps a local occupancy grid of the scan points that are not on a tracked
person and starts no track on an occupied cell: a coat stand or a chair's legs look like
legs in every scan, but they never move, so their cells fill up while the people's cells
empty again as the people walk on. :class:`StaticMap` is that grid, in the tracker's
fixed frame:

* a fixed camera or scanner: the fixed frame is the sensor's own (or its floor frame),
  and the map is a background model of what is always there;
* a moving robot: the fixed frame is the odometry frame, so what stands still stays in
  its cells while the robot moves.

A cell is *static* once it held points in at least ``min_frames`` frames and was seen
occupied within the last ``forget_frames`` frames (a chair moved away frees its cells
again). The grid is hashed, so it needs no bounds: a cell ``(i, j)`` lives at
``hash(i, j) mod table_size``; two far-apart cells may share a slot, which at worst
marks a free cell static; only occupied cells count, and the default table of 2^20
slots holds a few thousand of them with rare clashes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError

__all__ = ["StaticMap", "StaticMapConfig"]

_P1, _P2 = np.int64(73856093), np.int64(19349663)


@dataclass(frozen=True)
class StaticMapConfig:
    """The occupancy map of non-person points."""

    cell_size: float = field(0.1, description="side of a grid cell (m)")
    min_frames: int = field(15, description="frames a cell must hold points before it is static")
    forget_frames: int = field(300, description="a cell not seen occupied for this many frames is free again")
    person_radius: float = field(0.45, description="points within this distance (m) of a tracked person are not added")
    query_radius: float = field(0.15, description="a detection is on static clutter when a static cell lies this close (m)")
    table_bits: int = field(20, description="the hashed grid holds 2**table_bits cells")

    def __post_init__(self) -> None:
        if not (self.cell_size > 0 and self.person_radius >= 0 and self.query_radius >= 0):
            raise InputError("StaticMapConfig: cell_size must be > 0, person_radius and query_radius >= 0")
        if self.min_frames < 1 or self.forget_frames < self.min_frames:
            raise InputError(f"StaticMapConfig: need 1 <= min_frames <= forget_frames, got {self.min_frames}, "
                             f"{self.forget_frames}")
        if not 8 <= self.table_bits <= 26:
            raise InputError(f"StaticMapConfig.table_bits must lie in 8..26, got {self.table_bits}")


class StaticMap:
    """Occupancy counts of non-person points in a fixed frame (see the module docstring).

    Parameters
    ----------
    config : StaticMapConfig, optional

    Attributes
    ----------
    frame_ : int
        Frames added so far.
    """

    def __init__(self, config: StaticMapConfig | None = None) -> None:
        self.config = config if config is not None else StaticMapConfig()
        size = 1 << self.config.table_bits
        self._count = np.zeros(size, dtype=np.int32)
        self._last = np.full(size, -(1 << 30), dtype=np.int32)
        self.frame_ = 0
        r = self.config.query_radius / self.config.cell_size
        k = int(np.ceil(r))
        di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        near = np.hypot(np.maximum(np.abs(di) - 0.5, 0), np.maximum(np.abs(dj) - 0.5, 0)) <= r
        self._offsets = np.column_stack([di[near], dj[near]]).astype(np.int64)

    def _slots(self, cells: np.ndarray) -> np.ndarray:
        h = (cells[..., 0] * _P1) ^ (cells[..., 1] * _P2)
        return (h & ((1 << self.config.table_bits) - 1)).astype(np.int64)

    def _cells(self, points: np.ndarray) -> np.ndarray:
        return np.floor(points / self.config.cell_size).astype(np.int64)

    def add(self, points: np.ndarray, people: np.ndarray | None = None) -> None:
        """Add one frame's points, leaving out those near tracked people.

        Parameters
        ----------
        points : ndarray of shape (n, 2)
            The frame's points (floor plane, fixed frame); NaN rows are ignored.
        people : ndarray of shape (m, 2), optional
            Positions of tracked people (fixed frame): points within ``person_radius`` are left out.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if people is not None and len(people) and len(pts):
            ppl = np.asarray(people, dtype=np.float64).reshape(-1, 2)
            d2 = ((pts[:, None, :] - ppl[None, :, :]) ** 2).sum(axis=2).min(axis=1)
            pts = pts[d2 > self.config.person_radius**2]
        frame = self.frame_
        self.frame_ += 1
        if not len(pts):
            return
        slots = np.unique(self._slots(self._cells(pts)))
        stale = frame - self._last[slots] > self.config.forget_frames
        self._count[slots] = np.where(stale, 1, self._count[slots] + 1)
        self._last[slots] = frame

    def is_static(self, positions: np.ndarray) -> np.ndarray:
        """Whether a static cell lies within ``query_radius`` of each position.

        Parameters
        ----------
        positions : ndarray of shape (n, 2)
            Fixed frame.

        Returns
        -------
        ndarray of shape (n,), bool
        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        if not len(pos):
            return np.zeros(0, dtype=bool)
        cells = self._cells(pos)[:, None, :] + self._offsets[None, :, :]
        slots = self._slots(cells)
        fresh = self.frame_ - 1 - self._last[slots] <= self.config.forget_frames
        return ((self._count[slots] >= self.config.min_frames) & fresh).any(axis=1)

    def static_cells(self) -> int:
        """Number of slots that are static now (for logs and tests)."""
        fresh = self.frame_ - 1 - self._last <= self.config.forget_frames
        return int(np.sum((self._count >= self.config.min_frames) & fresh))
