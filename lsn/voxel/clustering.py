"""Clusters of occupied voxels and the paper's candidate gates.

Clusters are the connected components of the occupied voxels of the merged cloud
(26-neighbourhood by default: two voxels touching at a corner belong together,
i.e. a Euclidean clustering with a distance of about one voxel diagonal). A
cluster is a human candidate when its box is 0.5-2.0 m high, 0.2-2.0 m wide and
its bottom is at most 0.2 m above the floor (section 2.1 of the paper).

Beyond the paper (``ClusterConfig.split_width``, on by default; 0 in the ``voxel_paper``
pipeline): people who touch are one connected cluster, so a cluster wider than 0.6 m with two
or more head tops seen from above is cut between them (:func:`split_at_heads`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import connected_components

from lsn.config import field
from lsn.errors import InputError
from lsn.voxel.merge import VoxelCloud
from lsn.voxel_grid import CellIndex, CleanTable


@dataclass(frozen=True)
class ClusterConfig:
    """Segmentation of the merged grid and the candidate gates (metres)."""

    connectivity: int = field(3, description="voxel neighbourhood: 1 = 6 faces, 2 = 18 edges, 3 = 26 corners")
    min_intensity: float = field(0.0, description="voxels of at most this intensity count as empty")
    min_voxels: int = field(10, description="clusters of fewer voxels are dropped before gating (noise)")
    min_height: float = field(0.5, description="candidate box height at least this (m)")
    max_height: float = field(2.0, description="candidate box height at most this (m)")
    min_width: float = field(0.2, description="the larger of the box's x and y extents at least this (m)")
    max_width: float = field(2.0, description="both the box's x and y extents at most this (m)")
    max_floor_gap: float = field(0.2, description="bottom of the box at most this above the floor z = 0 (m)")
    split_width: float = field(0.6, description="a cluster wider than this (m, the larger of its x and y extents) is "
                               "cut between its heads (split_at_heads); 0: never (the paper)")
    head_separation: float = field(0.3, description="split_at_heads: two heads' tops at least this far apart (m, top "
                                   "view)")
    head_min_height: float = field(1.0, description="split_at_heads: a head's top at least this high above z = 0 (m)")
    head_dip: float = field(0.15, description="split_at_heads: between two heads the top view falls at least this far "
                            "below the lower one (m: shoulders, a gap)")
    head_max_area: float = field(0.1, description="split_at_heads: a head's top, the top view within 0.1 m of its "
                                 "highest point, covers at most this (m^2); a table, machine or shelf top covers more")

    def __post_init__(self) -> None:
        if self.connectivity not in (1, 2, 3):
            raise InputError(f"connectivity must be 1, 2 or 3, got {self.connectivity}")
        if not (0 <= self.min_height <= self.max_height and 0 <= self.min_width <= self.max_width):
            raise InputError("need 0 <= min_height <= max_height and 0 <= min_width <= max_width")
        if not (self.split_width >= 0 and self.head_separation > 0 and self.head_dip > 0 and self.head_max_area > 0):
            raise InputError("ClusterConfig: need split_width >= 0 and head_separation, head_dip, head_max_area > 0")


@dataclass(frozen=True)
class Cluster:
    """One connected set of occupied voxels.

    Attributes
    ----------
    label : int
        Its component number (0-based, in the order of its first voxel).
    indices : ndarray of shape (n_voxels, 3), int64
        Grid indices (ix, iy, iz) of its voxels.
    intensity : ndarray of shape (n_voxels,)
        Their intensities.
    origin : ndarray of shape (3,)
        Floor-frame corner of grid voxel (0, 0, 0).
    voxel_size : float
    index_min, index_max : ndarray of shape (3,), int64
        Smallest and largest grid index along x, y, z (computed from ``indices`` when not given).
    """

    label: int
    indices: np.ndarray
    intensity: np.ndarray
    origin: np.ndarray
    voxel_size: float
    index_min: np.ndarray = None  # type: ignore[assignment]
    index_max: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if len(self.indices) == 0:
            raise InputError("a Cluster needs at least one voxel")
        if self.index_min is None:
            object.__setattr__(self, "index_min", self.indices.min(axis=0))
        if self.index_max is None:
            object.__setattr__(self, "index_max", self.indices.max(axis=0))

    @property
    def n_voxels(self) -> int:
        return int(len(self.indices))

    @property
    def box_min(self) -> np.ndarray:
        """Floor-frame lower corner of its box (voxel faces), shape (3,)."""
        return self.origin + self.index_min * self.voxel_size

    @property
    def box_max(self) -> np.ndarray:
        """Floor-frame upper corner of its box (voxel faces), shape (3,)."""
        return self.origin + (self.index_max + 1) * self.voxel_size

    @property
    def center(self) -> np.ndarray:
        """Centre of the box (the paper's reported position), shape (3,)."""
        return 0.5 * (self.box_min + self.box_max)

    @property
    def size(self) -> np.ndarray:
        """Extent (x, y, z) of the box, shape (3,)."""
        return (self.index_max - self.index_min + 1) * self.voxel_size

    def box(self) -> np.ndarray:
        """Its intensities in a dense (nx, ny, nz) array spanning its box (0 elsewhere)."""
        lo = self.index_min
        out = np.zeros(tuple(self.index_max - lo + 1), dtype=np.float64)
        rel = self.indices - lo
        out[rel[:, 0], rel[:, 1], rel[:, 2]] = self.intensity
        return out


def _offsets(connectivity: int) -> np.ndarray:
    """The half of the neighbour offsets (dx, dy, dz) that are lexicographically positive."""
    out = []
    for dx in (0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                if (dx, dy, dz) > (0, 0, 0) and abs(dx) + abs(dy) + abs(dz) <= connectivity:
                    out.append((dx, dy, dz))
    return np.array(out, dtype=np.int64)


def cluster_voxels(cloud: VoxelCloud, config: ClusterConfig | None = None,
                   table: CleanTable | None = None) -> list[Cluster]:
    """Connected components of the occupied voxels of ``cloud`` (sparse: cost grows with occupied voxels).

    Neighbours are found by :class:`lsn.voxel_grid.CellIndex` lookups (one per half-offset of the
    neighbourhood), the components by ``scipy.sparse.csgraph.connected_components``.

    Parameters
    ----------
    cloud : VoxelCloud
    config : ClusterConfig, optional
    table : lsn.voxel_grid.CleanTable, optional
        A lookup table kept between calls (as :class:`VoxelCnnDetector` does): without one, each
        call fills a fresh table of the occupied voxels' bounding box (several ms on a 10 m room).

    Returns
    -------
    list of Cluster
        Every component of at least ``min_voxels`` voxels, before gating, by first voxel.
    """
    config = config or ClusterConfig()
    nx, ny, nz = cloud.shape
    keys, values = cloud.keys, cloud.values  # sorted keys of the occupied voxels
    if config.min_intensity > 0.0:
        strong = values > config.min_intensity
        keys, values = keys[strong], values[strong]
    if len(keys) == 0:
        return []
    ix, rem = np.divmod(keys, ny * nz)
    iy, iz = np.divmod(rem, nz)
    # Voxel i and its neighbour j at each half-offset, looked up in a dense table (pad 1: no wrap-around).
    index = CellIndex(np.column_stack([ix, iy, iz]), pad=1, table=table if table is not None else CleanTable())
    rows, cols = [], []
    try:
        for off in _offsets(config.connectivity):
            found = index.find(index.keys + index.offset_key(tuple(int(o) for o in off)))
            src = np.flatnonzero(found >= 0)
            rows.append(src)
            cols.append(np.take(found, src))
    finally:
        index.release()
    r, c = np.concatenate(rows), np.concatenate(cols)
    # float64 weights in COO: connected_components converts to float64 CSR anyway (one copy fewer).
    graph = sparse.coo_matrix((np.ones(len(r)), (r, c)), shape=(len(keys), len(keys)))
    _, comp = connected_components(graph, directed=False)
    counts = np.bincount(comp)
    big = np.flatnonzero(counts >= config.min_voxels)
    if len(big) == 0:
        return []
    sel = np.flatnonzero(np.isin(comp, big))
    order = sel[np.argsort(comp[sel], kind="stable")]
    bounds = np.cumsum(counts[big])[:-1]
    idx_all = np.column_stack([ix[order], iy[order], iz[order]])
    val_all = values[order]
    starts = np.r_[0, bounds]
    lo_all = np.minimum.reduceat(idx_all, starts, axis=0)
    hi_all = np.maximum.reduceat(idx_all, starts, axis=0)
    out = [
        Cluster(int(lab), idx, val, cloud.origin, cloud.voxel_size, lo, hi)
        for lab, idx, val, lo, hi in zip(big, np.split(idx_all, bounds), np.split(val_all, bounds), lo_all, hi_all)
    ]
    if config.split_width > 0:
        out = [part for c in out for part in split_at_heads(c, config)]
    return out


def _head_tops(top: np.ndarray, config: ClusterConfig, voxel_size: float, floor: float) -> np.ndarray:
    """Grid (i, j) of the head tops in a top-view height map ``top`` (m above z = 0, NaN: empty column), highest first.

    A head is a plateau of local maxima (over a 0.2 m window) at least ``head_min_height`` high
    whose top (the connected top view within 0.1 m of it) covers at most ``head_max_area``; a
    lower one counts only ``head_separation`` away from every higher head and with the height
    map falling ``head_dip`` below it somewhere on the straight line between them.
    """
    from scipy import ndimage

    filled = np.where(np.isnan(top), floor, top)
    k = 2 * max(1, int(round(0.1 / voxel_size))) + 1
    peak = (filled >= ndimage.maximum_filter(filled, size=k, mode="constant", cval=floor)) & (
        filled >= config.head_min_height)
    lab, n = ndimage.label(peak)
    if n < 2:
        return np.zeros((0, 2))
    max_cells = config.head_max_area / voxel_size**2
    sizes = np.bincount(lab.ravel(), minlength=n + 1)[1:]
    boxes = ndimage.find_objects(lab)
    # one cell of each plateau (its first in its box) and its height; a plateau as big as a head's whole top is a
    # flat top (a table, a shelf): dropped at once
    cells = np.array([np.argwhere(lab[b] == q + 1)[0] + (b[0].start, b[1].start) for q, b in enumerate(boxes)])
    heights = filled[cells[:, 0], cells[:, 1]]
    order = [int(q) for q in np.argsort(-heights, kind="stable") if sizes[q] <= max_cells]
    if len(order) < 2:
        return np.zeros((0, 2))
    sep = config.head_separation / voxel_size
    w = int(np.ceil(np.sqrt(max_cells))) + 1  # a head's top fits in a window of +-w cells round its peak
    nx, ny = filled.shape
    kept: list[int] = []
    for p in order:
        i, j = cells[p]
        near = [q for q in kept if np.hypot(*(cells[p] - cells[q])) < sep]
        if near:
            continue  # the same head or shoulder as a higher top
        dips = True
        for q in kept:
            d = float(np.hypot(*(cells[p] - cells[q])))
            steps = np.linspace(0.0, 1.0, int(np.ceil(d)) + 2)
            line = np.rint(cells[q] + steps[:, None] * (cells[p] - cells[q])).astype(np.int64)
            if filled[line[:, 0], line[:, 1]].min() > min(heights[p], heights[q]) - config.head_dip:
                dips = False  # no dip: one body (a raised arm, a box carried before the chest)
                break
        if not dips:
            continue
        i0, j0 = max(i - w, 0), max(j - w, 0)
        cap, _ = ndimage.label(filled[i0 : i + w + 1, j0 : j + w + 1] >= heights[p] - 0.1)
        capped = cap == cap[i - i0, j - j0]
        edge = (capped[0].any() and i0 > 0) or (capped[-1].any() and i + w + 1 < nx) or (
            capped[:, 0].any() and j0 > 0) or (capped[:, -1].any() and j + w + 1 < ny)
        if edge or np.count_nonzero(capped) > max_cells:
            continue  # a flat top: furniture, not a head
        kept.append(p)
    if len(kept) < 2:
        return np.zeros((0, 2))
    return np.array([[float(b[0].start + b[0].stop - 1) / 2, float(b[1].start + b[1].stop - 1) / 2]
                     for b in (boxes[q] for q in kept)])


def split_at_heads(cluster: Cluster, config: ClusterConfig) -> list[Cluster]:
    """``cluster`` cut between the people in it, or ``[cluster]``.

    People who touch (shoulder to shoulder, in a queue) are one connected cluster, which the
    classifier then sees as one wide shape. Seen from above their heads stand apart: a cluster
    wider than ``split_width`` that passes the height and floor-gap gates, with two or more head
    tops (:func:`_head_tops`), is cut into one part per head, every voxel going to the nearest head in the top view (a part under
    ``min_voxels`` voxels is dropped). Furniture has no head, so a person merged with a desk stays
    one cluster.
    """
    size = cluster.size
    if config.split_width <= 0 or max(size[0], size[1]) <= config.split_width + 1e-9:
        return [cluster]
    if not (config.min_height - 1e-9 <= size[2] <= config.max_height + 1e-9
            and cluster.box_min[2] <= config.max_floor_gap + 1e-9):
        return [cluster]  # not cut: a person merged with a wall or a 2 m shelf stays one with it
    vs = cluster.voxel_size
    rel = cluster.indices - cluster.index_min
    nx, ny = int(rel[:, 0].max()) + 1, int(rel[:, 1].max()) + 1
    top_i = np.full((nx, ny), -1, dtype=np.int64)
    np.maximum.at(top_i, (rel[:, 0], rel[:, 1]), cluster.indices[:, 2])
    top = np.where(top_i >= 0, cluster.origin[2] + (top_i + 1) * vs, np.nan)
    heads = _head_tops(top, config, vs, floor=0.0)
    if len(heads) < 2:
        return [cluster]
    d2 = (rel[:, 0:1] - heads[None, :, 0]) ** 2 + (rel[:, 1:2] - heads[None, :, 1]) ** 2
    owner = np.argmin(d2, axis=1)
    parts = []
    for h in range(len(heads)):
        sel = np.flatnonzero(owner == h)
        if len(sel) >= config.min_voxels:
            parts.append(Cluster(cluster.label, cluster.indices[sel], cluster.intensity[sel], cluster.origin, vs))
    return parts or [cluster]


def candidate_mask(clusters: Sequence[Cluster], config: ClusterConfig | None = None) -> np.ndarray:
    """Whether each of ``clusters`` passes the height, width and floor-gap gates: bool array (n_clusters,).

    One vectorised test over all clusters (the same arithmetic as :attr:`Cluster.size` and
    :attr:`Cluster.box_min`, so the same answers as :func:`is_candidate` one by one).
    """
    config = config or ClusterConfig()
    if len(clusters) == 0:
        return np.zeros(0, dtype=bool)
    lo = np.array([c.index_min for c in clusters])
    hi = np.array([c.index_max for c in clusters])
    vs = np.array([c.voxel_size for c in clusters])[:, None]
    floor = np.array([c.origin[2] for c in clusters])
    size = (hi - lo + 1) * vs
    width = np.maximum(size[:, 0], size[:, 1])
    eps = 1e-9
    return (
        (config.min_height - eps <= size[:, 2]) & (size[:, 2] <= config.max_height + eps)
        & (width >= config.min_width - eps) & (width <= config.max_width + eps)
        & (floor + lo[:, 2] * vs[:, 0] <= config.max_floor_gap + eps)
    )


def is_candidate(cluster: Cluster, config: ClusterConfig | None = None) -> bool:
    """Whether ``cluster`` passes the height, width and floor-gap gates (see :func:`candidate_mask`)."""
    return bool(candidate_mask([cluster], config)[0])


def candidate_clusters(cloud: VoxelCloud, config: ClusterConfig | None = None) -> list[Cluster]:
    """The clusters that pass the gates (see :func:`cluster_voxels`, :func:`is_candidate`)."""
    config = config or ClusterConfig()
    clusters = cluster_voxels(cloud, config)
    return [c for c, ok in zip(clusters, candidate_mask(clusters, config)) if ok]
