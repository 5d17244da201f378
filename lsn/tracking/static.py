"""Static clutter: an occupancy map of the points that belong to no tracked person.

leg_tracker keeps a local occupancy grid of the scan points that are not on a tracked
person and starts no track on an occupied cell: a coat stand or a chair's legs look like
legs in every scan, but they never move, so their cells stay occupied while the cells a
person walks through empty again. :class:`StaticMap` is that grid, in the tracker's
fixed frame:

* a fixed camera or scanner: the fixed frame is the sensor's own (or its floor frame),
  and the map is a background model of what is always there;
* a moving robot: the fixed frame is the odometry frame, so what stands still stays in
  its cells while the robot moves.

A cell is *static* once it has been occupied without a break for ``min_seconds``: every
frame it holds points counts, a gap of up to ``max_gap`` seconds (someone walking between
the sensor and a chair) does not break the run, a longer one starts it again (a chair
moved away frees its cells). Points within ``person_radius`` of a confirmed track are
never added, so a person who stands still while tracked does not become clutter, and
the cells a track has just been in start from nothing once it leaves. Beside those runs
the map keeps a second set over every point, those near tracks too: since when something
has stood in a cell, whoever it is (:meth:`StaticMap.query`), which tells a person who
walked up to a spot (there since the track came) from a chair the track was drawn onto
(there long before). The share of a frame's points in occupied cells that lie in cells occupied for ``min_seconds``
(``still_share_``) says whether the sensor stands still in the map's frame: most points of a still
scanner are, few of a robot driving without odometry (there every cell looks new). A cell counts as
occupied in a frame only with ``min_points`` points or more: a depth sensor's mixed
pixels (the points strewn along the rays that graze an edge of furniture) lie scattered
over the free floor beside it, a few to a cell but at the same spots in every frame, and
with one point enough they made that floor static. Only persistent
occupancy counts, not how often a cell was hit: a busy walkway that people cross
again and again never becomes static.

The grid is hashed, so it needs no bounds: a cell ``(i, j)`` lives at
``hash(i, j) mod table_size`` (splitmix64's finaliser of the packed pair: the classic
``i * p1 xor j * p2`` puts mirror-image cells such as (-19, 0) and (19, -1) in one slot
at this table size); two far-apart cells may share a slot, which at worst
marks a free cell static; only occupied cells count, and the default table of 2^20
slots holds a few thousand of them with rare clashes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError

__all__ = ["StaticMap", "StaticMapConfig"]

_M1, _M2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S32 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(32)
_LOW32 = np.uint64(0xFFFFFFFF)
_NEVER = -1e18


MAX_QUERY_CELLS = 50
"""Most cells a query radius may span (the offset table has about (2 x 50 + 1)**2 entries)."""


@dataclass(frozen=True)
class StaticMapConfig:
    """The occupancy map of non-person points."""

    cell_size: float = field(0.1, description="side of a grid cell (m)")
    min_seconds: float = field(2.0, description="a cell occupied without a break for this long (s) is static")
    max_gap: float = field(1.0, description="a cell not seen occupied for longer than this (s) starts its run again "
                           "(shorter gaps: someone passing in front)")
    person_radius: float = field(0.45, description="points within this distance (m) of a confirmed track are not added")
    query_radius: float = field(0.15, description="a detection is on static clutter when a static cell lies this close (m)")
    min_points: int = field(1, description="a cell counts as occupied in a frame only with at least this many points "
                            "(above 1: scattered mixed pixels do not make free floor static)")
    table_bits: int = field(20, description="the hashed grid holds 2**table_bits cells")

    def __post_init__(self) -> None:
        if not (self.cell_size > 0 and self.person_radius >= 0 and self.query_radius >= 0):
            raise InputError("StaticMapConfig: cell_size must be > 0, person_radius and query_radius >= 0")
        if not (self.min_seconds >= 0 and self.max_gap >= 0):
            raise InputError(f"StaticMapConfig: min_seconds and max_gap must be >= 0, got {self.min_seconds}, "
                             f"{self.max_gap}")
        if not (1e-3 <= self.cell_size < np.inf and self.query_radius <= MAX_QUERY_CELLS * self.cell_size):
            # a query radius of 1e6 m (or a cell of 1e-300 m) made an offset table of 2.8 PiB
            raise InputError(f"StaticMapConfig: need a finite cell_size >= 0.001 m and a query_radius of at most "
                             f"{MAX_QUERY_CELLS} cells, got {self.cell_size} and {self.query_radius}")
        if not 1 <= self.min_points <= 1_000_000:
            raise InputError(f"StaticMapConfig.min_points must lie in 1..1000000, got {self.min_points}")
        if not 8 <= self.table_bits <= 26:
            raise InputError(f"StaticMapConfig.table_bits must lie in 8..26, got {self.table_bits}")


class StaticMap:
    """Runs of occupancy of non-person points in a fixed frame (see the module docstring).

    Parameters
    ----------
    config : StaticMapConfig, optional

    Attributes
    ----------
    frame_ : int
        Frames added so far.
    stamp_ : float or None
        Stamp of the last frame added.
    """

    def __init__(self, config: StaticMapConfig | None = None) -> None:
        self.config = config if config is not None else StaticMapConfig()
        size = 1 << self.config.table_bits
        self._since = np.full(size, _NEVER)  # start of the current run of occupancy (s)
        self._last = np.full(size, _NEVER)  # last time the cell held points (s)
        self._since_all = np.full(size, _NEVER)  # the same two for every point, those near tracks too
        self._last_all = np.full(size, _NEVER)
        self.frame_ = 0
        self.stamp_: float | None = None
        self.still_share_ = 0.0
        r = self.config.query_radius / self.config.cell_size
        k = int(np.ceil(r))
        di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        near = np.hypot(np.maximum(np.abs(di) - 0.5, 0), np.maximum(np.abs(dj) - 0.5, 0)) <= r
        self._offsets = np.column_stack([di[near], dj[near]]).astype(np.int64)

    def _slots(self, cells: np.ndarray) -> np.ndarray:
        c = cells.astype(np.uint64)  # two's complement: -1 -> 2**64 - 1
        h = (c[..., 0] << _S32) | (c[..., 1] & _LOW32)
        with np.errstate(over="ignore"):
            h = (h ^ (h >> _S30)) * _M1
            h = (h ^ (h >> _S27)) * _M2
        h = h ^ (h >> _S31)
        return (h & np.uint64((1 << self.config.table_bits) - 1)).astype(np.int64)

    def _cells(self, points: np.ndarray) -> np.ndarray:
        return np.floor(points / self.config.cell_size).astype(np.int64)

    def add(self, points: np.ndarray, stamp: float, people: np.ndarray | None = None) -> None:
        """Add one frame's points, leaving out those near confirmed tracks.

        Parameters
        ----------
        points : ndarray of shape (n, 2)
            The frame's points (floor plane, fixed frame); NaN rows are ignored.
        stamp : float
            Time of the frame (s); a stamp before the last one counts as the last one.
        people : ndarray of shape (m, 2), optional
            Positions of confirmed tracks (fixed frame): points within ``person_radius`` are left out.
        """
        if not np.isfinite(stamp):
            raise InputError(f"StaticMap.add: stamp must be finite, got {stamp}")
        now = float(stamp) if self.stamp_ is None else max(self.stamp_, float(stamp))
        self.stamp_ = now
        self.frame_ += 1
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if not len(pts):
            return
        slots = self._slots(self._cells(pts))
        self._occupy(slots, now, self._since_all, self._last_all)
        occupied = self._last_all[slots] == now  # a cell with fewer than min_points has no run of its own
        self.still_share_ = (float(np.mean(now - self._since_all[slots[occupied]] >= self.config.min_seconds))
                             if occupied.any() else 0.0)
        if people is not None and len(people):
            ppl = np.asarray(people, dtype=np.float64).reshape(-1, 2)
            dx = pts[:, :1] - ppl[:, 0]
            dy = pts[:, 1:] - ppl[:, 1]
            slots = slots[~(dx * dx + dy * dy <= self.config.person_radius**2).any(axis=1)]
        self._occupy(slots, now, self._since, self._last)

    def _occupy(self, slots: np.ndarray, now: float, since: np.ndarray, last: np.ndarray) -> None:
        """Go on with (or start) the runs of the cells ``slots`` with ``min_points`` points in the frame at ``now``."""
        if self.config.min_points > 1:  # repeated slots otherwise get the same values: no np.unique needed
            slots, counts = np.unique(slots, return_counts=True)
            slots = slots[counts >= self.config.min_points]
        broken = now - last[slots] > self.config.max_gap
        since[slots] = np.where(broken, now, since[slots])
        last[slots] = now

    def _static_slots(self, slots: np.ndarray) -> np.ndarray:
        if self.stamp_ is None:
            return np.zeros(slots.shape, dtype=bool)
        last = self._last[slots]
        return (self.stamp_ - last <= self.config.max_gap) & (last - self._since[slots] >= self.config.min_seconds)

    def is_static(self, positions: np.ndarray) -> np.ndarray:
        """Whether a static cell lies within ``query_radius`` of each position (as of the last frame added).

        Parameters
        ----------
        positions : ndarray of shape (n, 2)
            Fixed frame.

        Returns
        -------
        ndarray of shape (n,), bool
        """
        return self.query(positions)[0]

    def query(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(``is_static``, ``present_since``) of each position, from one look at the cells within ``query_radius``.

        ``present_since`` (n,): since when (s) those cells have held points without a break, counting every
        point, those near tracks too (the earliest such run; inf where none is occupied now). A person who
        walked up and stands is there since they came; a chair since long before a track reached it.

        Parameters
        ----------
        positions : ndarray of shape (n, 2)
            Fixed frame.
        """
        pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        if not len(pos) or self.stamp_ is None:
            return np.zeros(len(pos), dtype=bool), np.full(len(pos), np.inf)
        slots = self._slots(self._cells(pos)[:, None, :] + self._offsets[None, :, :])
        current = self.stamp_ - self._last_all[slots] <= self.config.max_gap
        return (self._static_slots(slots).any(axis=1),
                np.where(current, self._since_all[slots], np.inf).min(axis=1))

    def static_cells(self) -> int:
        """Number of slots that are static now (for logs and tests)."""
        return int(np.sum(self._static_slots(np.arange(len(self._last)))))
