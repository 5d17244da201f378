"""Merging several depth sensors into one voxel cloud with distance-compensated intensities.

Each sensor delivers points in its own frame (camera: x right, y down, z forward)
and a 4x4 sensor->floor pose. Every point is moved to the floor frame (z up, floor
at z = 0), cropped to the volume of interest and binned into cubic voxels. A
voxel's intensity is the number of points that fell in it, each point weighted by
``(range / reference_range) ** 2`` where ``range`` is its distance to its own
sensor: the density of points on a surface falls with the square of the range, so
the weight makes a surface's intensity independent of how far its sensor is (the
compressor of Dybedal et al. 2019 did this). Intensities of the same voxel seen by
several sensors add up.

The merged cloud is kept sparse: the sorted integer keys of the occupied voxels of a
grid over the volume of interest and their intensities (summed by one ``np.bincount``
over the points' voxel ids, looked up in a scratch table of the grid). Clustering and
flattening work on those; :attr:`VoxelCloud.intensity` builds the dense grid on demand
(zeroing a 10 x 10 x 2.5 m grid of 4 cm voxels costs more than the rest of the binning).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.geometry import validate_pose


@dataclass(frozen=True)
class MergeConfig:
    """Voxel grid and volume of interest of the merged cloud (floor frame, metres)."""

    voxel_size: float = field(0.04, description="edge of a cubic voxel (m); the paper and the real images use 0.04")
    volume_min: tuple[float, float, float] = field(
        (0.0, 0.0, 0.08), description="lower corner (x, y, z) of the volume of interest; z above 0 cuts the floor away"
    )
    volume_max: tuple[float, float, float] = field(
        (10.0, 10.0, 2.5), description="upper corner (x, y, z) of the volume of interest"
    )
    reference_range: float = field(
        3.0, description="range (m) at which one point adds intensity 1; a point at range r adds (r / reference_range)**2"
    )
    min_range: float = field(0.3, description="points nearer their sensor than this (m) are dropped")
    max_range: float = field(10.0, description="points farther from their sensor than this (m) are dropped")

    def __post_init__(self) -> None:
        if not (self.voxel_size > 0 and np.isfinite(self.voxel_size)):
            raise InputError(f"voxel_size must be a positive number, got {self.voxel_size}")
        lo, hi = np.asarray(self.volume_min, float), np.asarray(self.volume_max, float)
        if lo.shape != (3,) or hi.shape != (3,) or not np.all(np.isfinite(lo)) or not np.all(np.isfinite(hi)):
            raise InputError(f"volume_min/volume_max must be 3 finite numbers, got {self.volume_min}, {self.volume_max}")
        if not np.all(hi > lo):
            raise InputError(f"volume_max {self.volume_max} must exceed volume_min {self.volume_min} on every axis")
        if not self.reference_range > 0:
            raise InputError(f"reference_range must be positive, got {self.reference_range}")
        if not 0 <= self.min_range < self.max_range:
            raise InputError(f"need 0 <= min_range < max_range, got {self.min_range}, {self.max_range}")

    @property
    def grid_shape(self) -> tuple[int, int, int]:
        """Number of voxels along x, y, z."""
        ext = (np.asarray(self.volume_max) - np.asarray(self.volume_min)) / self.voxel_size
        n = np.ceil(ext - 1e-9).astype(int)
        return int(n[0]), int(n[1]), int(n[2])


@dataclass(frozen=True, eq=False)
class VoxelCloud:
    """A merged voxel cloud: the occupied voxels of a grid over the volume of interest.

    Attributes
    ----------
    keys : ndarray of shape (n_occupied,), int64
        Sorted flat indices ``ix * ny * nz + iy * nz + iz`` of the occupied voxels.
    values : ndarray of shape (n_occupied,), float64
        Their summed, distance-compensated intensities.
    shape : tuple of int
        ``(nx, ny, nz)``, voxels of the grid along x, y, z.
    origin : ndarray of shape (3,)
        Floor-frame position of the lower corner of voxel (0, 0, 0).
    voxel_size : float
    """

    keys: np.ndarray
    values: np.ndarray
    shape: tuple[int, int, int]
    origin: np.ndarray
    voxel_size: float
    _dense: list[np.ndarray] = dataclasses.field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        if len(self.shape) != 3 or self.keys.shape != self.values.shape or self.keys.ndim != 1:
            raise InputError(f"VoxelCloud needs a 3-D shape and one value per key, got shape {self.shape}, "
                             f"{self.keys.shape} keys, {self.values.shape} values")
        object.__setattr__(self, "shape", tuple(int(n) for n in self.shape))

    @classmethod
    def from_grid(cls, intensity: np.ndarray, origin: np.ndarray, voxel_size: float) -> VoxelCloud:
        """The cloud of a dense (nx, ny, nz) grid of non-negative intensities (0 = empty)."""
        grid = np.asarray(intensity, dtype=np.float64)
        if grid.ndim != 3:
            raise InputError(f"intensity must be a 3-D grid, got shape {grid.shape}")
        flat = grid.ravel()
        keys = np.flatnonzero(flat)
        return cls(keys, flat[keys], grid.shape, np.asarray(origin, dtype=np.float64), float(voxel_size))

    @property
    def intensity(self) -> np.ndarray:
        """The dense grid (nx, ny, nz) of intensities, 0 where empty (built on first use, read-only)."""
        if not self._dense:
            grid = np.zeros(self.shape)
            grid.ravel()[self.keys] = self.values
            grid.flags.writeable = False
            self._dense.append(grid)
        return self._dense[0]

    def occupied_keys(self) -> np.ndarray:
        """Sorted flat indices (into ``intensity.ravel()``) of the occupied voxels (``keys``)."""
        return self.keys

    def occupied(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices (n, 3) int and intensities (n,) of the voxels of positive intensity, in key order."""
        pos = self.values > 0
        idx = np.column_stack(np.unravel_index(self.keys[pos], self.shape)).astype(np.int64)
        return idx, self.values[pos]

    def centers(self, indices: np.ndarray) -> np.ndarray:
        """Floor-frame centres (n, 3) of voxels with integer ``indices`` (n, 3)."""
        return self.origin + (np.asarray(indices, dtype=np.float64) + 0.5) * self.voxel_size

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres (n, 3) and intensities (n,) of the non-empty voxels (the paper's merged cloud)."""
        idx, val = self.occupied()
        return self.centers(idx), val


def _sensor_points(cloud: np.ndarray, name: str) -> np.ndarray:
    arr = np.asarray(cloud)
    if arr.ndim == 3 and arr.shape[2] == 3:  # organized (h, w, 3)
        arr = arr.reshape(-1, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must have shape (n, 3) or (h, w, 3), got {arr.shape}")
    if arr.dtype.kind != "f":
        raise InputError(f"{name} must hold floating point coordinates, got dtype {arr.dtype}")
    return arr


def _axis(row: np.ndarray, offset: float, xyz: np.ndarray) -> np.ndarray:
    """``row[0] * x + row[1] * y + row[2] * z + offset`` of the rows (3, n) of ``xyz``, in its dtype."""
    r = [float(c) for c in row]  # Python floats keep float32 clouds float32
    out = xyz[0] * r[0]
    tmp = xyz[1] * r[1]
    out += tmp
    np.multiply(xyz[2], r[2], out=tmp)
    out += tmp
    out += offset
    return out


_CHUNK = 32768
"""Points per block of the height test: a block's temporaries stay in the CPU's L2 cache (about 30 % faster)."""


def _height_crop(pts: np.ndarray, row: np.ndarray, offset: float, nz: int) -> tuple[np.ndarray, np.ndarray]:
    """The points whose voxel height ``row . p + offset`` lies in ``[0, nz)``, as rows (3, k), and those heights (k,).

    The height test first: it removes the floor, most of a ceiling sensor's returns (NaN fails it too).
    Block by block, each as coordinate rows (3, n) by one transposing copy, then 1-D passes (several
    times faster than (n, 3) column views, fancy indexing or matmul). Points keep their order.
    """
    kept, heights = [], []
    for start in range(0, len(pts), _CHUNK):
        xyz = np.ascontiguousarray(pts[start : start + _CHUNK].T)
        v = _axis(row, offset, xyz)
        ok = v >= 0
        ok &= v < nz
        sel = np.flatnonzero(ok)
        kept.append(np.take(xyz, sel, axis=1))
        heights.append(np.take(v, sel))
    if len(kept) == 1:
        return kept[0], heights[0]
    if not kept:
        return np.zeros((3, 0), dtype=pts.dtype), np.zeros(0, dtype=pts.dtype)
    return np.concatenate(kept, axis=1), np.concatenate(heights)


def voxel_keys(
    clouds: Sequence[np.ndarray], poses: Sequence[np.ndarray], config: MergeConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Flat voxel keys and point weights of every kept point of every sensor.

    Parameters
    ----------
    clouds : sequence of arrays of shape (n_i, 3) or (h, w, 3)
        Points of each sensor in its own frame; NaN / inf mark "no return".
    poses : sequence of arrays of shape (4, 4)
        Sensor->floor transform of each sensor.
    config : MergeConfig

    Returns
    -------
    keys : ndarray of shape (m,), int64
        ``ix * ny * nz + iy * nz + iz`` of each kept point.
    weights : ndarray of shape (m,), float64
        ``(range / reference_range) ** 2`` of each kept point.
    """
    if len(clouds) != len(poses):
        raise InputError(f"got {len(clouds)} clouds but {len(poses)} poses")
    nx, ny, nz = config.grid_shape
    lo = np.asarray(config.volume_min, dtype=np.float64)
    inv = 1.0 / config.voxel_size
    all_keys, all_w = [], []
    r2min, r2max = config.min_range**2, config.max_range**2
    ref2 = 1.0 / config.reference_range**2
    for i, (cloud, pose) in enumerate(zip(clouds, poses)):
        pts = _sensor_points(cloud, f"clouds[{i}]")
        p = validate_pose(pose, f"poses[{i}]")
        rows = p[:3, :3] * inv
        offs = [float(v) for v in (p[:3, 3] - lo) * inv]
        xyz, vz = _height_crop(pts, rows[2], offs[2], nz)
        r2 = xyz[0] * xyz[0]
        r2 += xyz[1] * xyz[1]
        r2 += xyz[2] * xyz[2]
        keep = r2 >= r2min
        keep &= r2 <= r2max
        vx, vy = _axis(rows[0], offs[0], xyz), _axis(rows[1], offs[1], xyz)
        keep &= vx >= 0
        keep &= vx < nx
        keep &= vy >= 0
        keep &= vy < ny
        kept = np.flatnonzero(keep)
        # Truncation == floor for the kept (non-negative) coordinates.
        key = np.take(vx, kept).astype(np.int64)
        key *= ny
        key += np.take(vy, kept).astype(np.int64)
        key *= nz
        key += np.take(vz, kept).astype(np.int64)
        all_keys.append(key)
        w = np.take(r2, kept).astype(np.float64)
        w *= ref2
        all_w.append(w)
    if not all_keys:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    return np.concatenate(all_keys), np.concatenate(all_w)


_MAX_TABLE = 1 << 28
"""Grids of more voxels than this are binned by ``np.unique`` instead of a scratch table (1 GiB of int32)."""


def sum_by_key(keys: np.ndarray, weights: np.ndarray, n_keys: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted distinct ``keys`` and the sum of the ``weights`` of each.

    Parameters
    ----------
    keys : ndarray of shape (m,), int
        Values in ``[0, n_keys)``.
    weights : ndarray of shape (m,)
    n_keys : int

    Returns
    -------
    unique : ndarray of shape (k,), int64
        Sorted distinct keys.
    sums : ndarray of shape (k,), float64
        Sum of the weights of each, added in input order (``np.bincount``: the same values as
        ``np.bincount(keys, weights, minlength=n_keys)[unique]`` without zeroing ``n_keys`` bins).
    """
    keys = np.asarray(keys, dtype=np.int64)
    if len(keys) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    if n_keys > _MAX_TABLE or len(keys) >= 2**31:
        unique, inverse = np.unique(keys, return_inverse=True)
    else:
        # A scratch table, never initialised: only entries written here are read back.
        table = np.empty(n_keys, dtype=np.int32)
        order = np.arange(len(keys), dtype=np.int32)
        table[keys] = order  # one writer of each key wins
        unique = np.sort(keys[table[keys] == order])
        table[unique] = np.arange(len(unique), dtype=np.int32)
        inverse = table[keys]
    return unique, np.bincount(inverse, weights=weights, minlength=len(unique))


def merge_clouds(
    clouds: Sequence[np.ndarray], poses: Sequence[np.ndarray], config: MergeConfig | None = None
) -> VoxelCloud:
    """Merge the clouds of several posed sensors into one voxel cloud.

    Parameters
    ----------
    clouds : sequence of arrays of shape (n_i, 3) or (h, w, 3)
        Points of each sensor in its own frame (metres); NaN / inf where nothing returned.
    poses : sequence of arrays of shape (4, 4)
        Sensor->floor transform of each sensor.
    config : MergeConfig, optional

    Returns
    -------
    VoxelCloud
        The occupied voxels of the grid over the volume of interest and their summed,
        distance-compensated intensities.
    """
    config = config or MergeConfig()
    keys, weights = voxel_keys(clouds, poses, config)
    shape = config.grid_shape
    occupied, values = sum_by_key(keys, weights, shape[0] * shape[1] * shape[2])
    return VoxelCloud(occupied, values, shape, np.asarray(config.volume_min, dtype=np.float64), float(config.voxel_size))
