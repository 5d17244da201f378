"""Voxel-grid subsampling: one point (the centroid) per occupied cubic cell.

Grouping the points by cell is the costly part. :class:`VoxelGrid` does it in O(n) with a
dense lookup table over the cloud's bounding box of cells that it keeps between calls
(``table[key] = i`` then ``table[key]`` gives every point its cell's representative: no
sort, no hashing in Python). When the box has too many cells (a huge cloud) it falls back
to ``np.unique`` on the integer keys. Both give the same cells.

:class:`CellIndex` answers "which voxel is at integer cell (i, j, k)?" for the grid-based
neighbour searches of the normals and clustering stages.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError

_MAX_TABLE = 1 << 24  # cells of the dense lookup table (64 MiB of int32)


@dataclass(frozen=True)
class VoxelConfig:
    """Voxel-grid subsampling."""

    size: float = field(0.03, description="edge of the cubic cells (m); the paper uses 3 cm")

    def __post_init__(self) -> None:
        if not self.size > 0:
            raise InputError(f"VoxelConfig.size must be > 0, got {self.size}")


@dataclass(frozen=True)
class Voxels:
    """Result of :class:`VoxelGrid`.

    Attributes
    ----------
    centroids : ndarray of shape (m, 3)
        Mean of the points of each occupied cell.
    inverse : ndarray of shape (n,) int64
        Voxel of each input point (``centroids[inverse]`` is a point's voxel).
    counts : ndarray of shape (m,) int64
        Points per voxel.
    cells : ndarray of shape (m, 3) int64
        Integer cell coordinates ``floor(p / size)`` of each voxel.
    """

    centroids: np.ndarray
    inverse: np.ndarray
    counts: np.ndarray
    cells: np.ndarray


class _Table:
    """A reusable dense int32 table; entries are never cleared, callers validate what they read."""

    def __init__(self) -> None:
        self.buf = np.zeros(0, dtype=np.int32)

    def get(self, size: int) -> np.ndarray:
        if self.buf.size < size:
            self.buf = np.zeros(max(size, int(self.buf.size * 1.5)), dtype=np.int32)
        return self.buf


class CleanTable:
    """A reusable dense int32 table that holds -1 except while a :class:`CellIndex` uses it."""

    def __init__(self) -> None:
        self.buf = np.full(0, -1, dtype=np.int32)

    def get(self, size: int) -> np.ndarray:
        if self.buf.size < size:
            self.buf = np.full(max(size, int(self.buf.size * 1.5)), -1, dtype=np.int32)
        return self.buf


class CellIndex:
    """Lookup of voxel ids by integer cell, over a padded bounding box of cells.

    Parameters
    ----------
    cells : ndarray of shape (m, 3) int64
        Distinct integer cells, voxel ``v`` at ``cells[v]``.
    pad : int
        Cells of margin around the box so that offsets up to ``pad`` never wrap.
    """

    def __init__(self, cells: np.ndarray, pad: int = 2, table: _Table | CleanTable | None = None) -> None:
        cells = np.asarray(cells, dtype=np.int64)
        self.m = len(cells)
        cols = [np.ascontiguousarray(cells[:, j]) for j in range(3)]
        lo = np.array([c.min() - pad if self.m else 0 for c in cols], dtype=np.int64)
        hi = np.array([c.max() + pad if self.m else 0 for c in cols], dtype=np.int64)
        self.origin = lo
        self.dims = hi - lo + 1
        self.stride = np.array([self.dims[1] * self.dims[2], self.dims[2], 1], dtype=np.int64)
        self.keys = (cols[0] - lo[0]) * self.stride[0] + (cols[1] - lo[1]) * self.stride[1] + (cols[2] - lo[2])
        total = int(np.prod(self.dims))
        self.dense = total <= _MAX_TABLE
        self.clean = isinstance(table, CleanTable)
        if self.dense:
            self.table = (table or _Table()).get(total)
            self.table[self.keys] = np.arange(self.m, dtype=np.int32)
        else:
            self.order = np.argsort(self.keys)
            self.sorted_keys = self.keys[self.order]

    def release(self) -> None:
        """Give a clean table back clean (its entries to -1)."""
        if self.dense and self.clean:
            self.table[self.keys] = -1

    def offset_key(self, offset: tuple[int, int, int]) -> int:
        """Linear key difference of an integer cell offset."""
        return int(np.dot(offset, self.stride))

    def find(self, keys: np.ndarray) -> np.ndarray:
        """Voxel id at each linear key, -1 where no voxel (keys must lie in the padded box)."""
        if self.m == 0:
            return np.full(len(keys), -1, dtype=np.int64)
        if self.dense:
            cand = self.table[keys]
            if self.clean:  # only this index's entries are set: no validation needed
                return cand
            np.clip(cand, 0, self.m - 1, out=cand)  # stale entries of earlier calls: validate
            return np.where(self.keys[cand] == keys, cand, -1)
        pos = np.searchsorted(self.sorted_keys, keys)
        np.clip(pos, 0, self.m - 1, out=pos)
        out = self.order[pos]
        out[self.sorted_keys[pos] != keys] = -1
        return out


# 13 of the 26 neighbour offsets: one of each +-pair
HALF_OFFSETS: tuple[tuple[int, int, int], ...] = tuple(
    (i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) > (0, 0, 0)
)


@dataclass(frozen=True)
class NeighbourPairs:
    """Every unordered pair of voxels in 26-neighbouring cells.

    Attributes
    ----------
    i, j : ndarray of shape (n_pairs,) int64
        Voxel ids, each pair once.
    d : ndarray of shape (n_pairs, 3)
        ``centroids[j] - centroids[i]``.
    d2 : ndarray of shape (n_pairs,)
        Squared length of ``d``.
    """

    i: np.ndarray
    j: np.ndarray
    d: np.ndarray
    d2: np.ndarray


def neighbour_pairs(centroids: np.ndarray, cells: np.ndarray, table: CleanTable | None = None) -> NeighbourPairs:
    """Pairs of voxels in 26-neighbouring cells (13 table lookups, no tree).

    Parameters
    ----------
    centroids : ndarray of shape (m, 3)
    cells : ndarray of shape (m, 3) int64
        Distinct integer cells of the voxels.
    """
    index = CellIndex(cells, pad=1, table=table if table is not None else CleanTable())
    ii, jj = [], []
    try:
        for off in HALF_OFFSETS:
            found = index.find(index.keys + index.offset_key(off))
            src = np.flatnonzero(found >= 0)
            ii.append(src)
            jj.append(np.take(found, src).astype(np.int64))
    finally:
        index.release()
    i = np.concatenate(ii) if ii else np.zeros(0, dtype=np.int64)
    j = np.concatenate(jj) if jj else np.zeros(0, dtype=np.int64)
    d = np.empty((len(i), 3), order="F")  # columns contiguous: the normals read them one by one
    for k in range(3):
        c = np.ascontiguousarray(centroids[:, k])
        d[:, k] = np.take(c, j) - np.take(c, i)
    d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
    return NeighbourPairs(i, j, d, d2)


# the 98 cell offsets at Chebyshev distance 2: the shell of the 5x5x5 block around a voxel
SHELL_OFFSETS: tuple[tuple[int, int, int], ...] = tuple(
    (i, j, k) for i in range(-2, 3) for j in range(-2, 3) for k in range(-2, 3) if max(abs(i), abs(j), abs(k)) == 2
)


def shell_pairs(centroids: np.ndarray, cells: np.ndarray, select: np.ndarray, table: CleanTable | None = None) -> NeighbourPairs:
    """Pairs of a selected voxel and a voxel in the 98 cells two cells away (the shell of its 5x5x5 block).

    With :func:`neighbour_pairs` (the 26 cells one away) this is every voxel of the 5x5x5 block around
    each selected voxel. A pair of two selected voxels comes once; ``i`` is always a selected voxel.

    Parameters
    ----------
    centroids : ndarray of shape (m, 3)
    cells : ndarray of shape (m, 3) int64
        Distinct integer cells of the voxels.
    select : ndarray of shape (m,) bool
        The voxels whose shell is looked up.
    """
    sel = np.flatnonzero(select)
    none = np.zeros(0, dtype=np.int64)
    if len(sel) == 0:
        return NeighbourPairs(none, none.copy(), np.zeros((0, 3)), np.zeros(0))
    index = CellIndex(cells, pad=2, table=table if table is not None else CleanTable())
    try:  # every (selected voxel, offset) key at once: one lookup, not 98 small ones
        shell = np.array(SHELL_OFFSETS, dtype=np.int64) @ index.stride
        found = index.find((index.keys[sel][:, None] + shell[None, :]).ravel())
    finally:
        index.release()
    hit = np.flatnonzero(found >= 0)
    i, j = sel[hit // len(SHELL_OFFSETS)], found[hit].astype(np.int64)
    keep = ~select[j] | (i < j)  # a pair of two selected voxels is found from both sides: once
    i, j = i[keep], j[keep]
    d = np.empty((len(i), 3), order="F")
    for k in range(3):
        c = np.ascontiguousarray(centroids[:, k])
        d[:, k] = np.take(c, j) - np.take(c, i)
    d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
    return NeighbourPairs(i, j, d, d2)


class VoxelGrid:
    """Voxel-grid subsampling with a lookup table reused between calls.

    Parameters
    ----------
    config : VoxelConfig
    """

    def __init__(self, config: VoxelConfig = VoxelConfig()) -> None:
        self.config = config
        self._table = _Table()
        self._clean = CleanTable()

    def pairs(self, voxels: Voxels) -> NeighbourPairs:
        """:func:`neighbour_pairs` of ``voxels``, reusing this grid's lookup table."""
        return neighbour_pairs(voxels.centroids, voxels.cells, self._clean)

    def shell_pairs(self, voxels: Voxels, select: np.ndarray) -> NeighbourPairs:
        """:func:`shell_pairs` of ``voxels``, reusing this grid's lookup table."""
        return shell_pairs(voxels.centroids, voxels.cells, select, self._clean)

    def __call__(self, points: np.ndarray) -> Voxels:
        """Subsample ``points`` of shape (n, 3) (finite float64) into voxel centroids."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise InputError(f"voxel grid: points must have shape (n, 3), got {p.shape}")
        n = len(p)
        if n == 0:
            z = np.zeros(0, dtype=np.int64)
            return Voxels(np.zeros((0, 3)), z, z.copy(), np.zeros((0, 3), dtype=np.int64))
        inv_size = 1.0 / self.config.size
        # per column: reductions over an (n, 3) array's axis 0 are slow in numpy
        cols = [np.floor(p[:, j] * inv_size).astype(np.int64) for j in range(3)]
        lo = [int(c.min()) for c in cols]
        dims = [int(c.max()) - lo[j] + 1 for j, c in enumerate(cols)]
        key = cols[0] - lo[0]
        key *= dims[1]
        key += cols[1] - lo[1]
        key *= dims[2]
        key += cols[2] - lo[2]
        total = dims[0] * dims[1] * dims[2]
        if total <= _MAX_TABLE:
            table = self._table.get(total)
            arange = np.arange(n, dtype=np.int32)
            table[key] = arange  # last writer of each cell becomes its representative
            reps = np.flatnonzero(table[key] == arange)
            table[key[reps]] = np.arange(len(reps), dtype=np.int32)  # then each cell holds its voxel
            inverse = table[key].astype(np.int64)
        else:  # pragma: no cover - only for clouds spanning > 16M cells
            _, reps, inverse = np.unique(key, return_index=True, return_inverse=True)
        m = len(reps)
        counts = np.bincount(inverse, minlength=m)
        centroids = np.empty((m, 3))
        inv_counts = 1.0 / counts
        for j in range(3):
            centroids[:, j] = np.bincount(inverse, weights=p[:, j], minlength=m) * inv_counts
        cells = np.empty((m, 3), dtype=np.int64)
        for j in range(3):
            cells[:, j] = np.take(cols[j], reps)
        return Voxels(centroids, inverse, counts, cells)


def voxel_subsample(points: np.ndarray, config: VoxelConfig = VoxelConfig()) -> Voxels:
    """One-shot :class:`VoxelGrid` (allocates its table each call)."""
    return VoxelGrid(config)(points)
