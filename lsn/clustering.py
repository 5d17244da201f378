"""Euclidean clustering inside each layer: connected components of a radius graph.

Two points of the same layer are linked when they are at most ``threshold`` apart (the
paper: 2 x the voxel size); a cluster is a connected component with at least
``min_size`` points. Two ways to find the links (``ClusteringConfig.method``):

* ``"radius"``: every pair within the threshold (``cKDTree.query_pairs``), exact;
* ``"grid"``: pairs of voxels in 26-neighbouring cells whose centroids are within the
  threshold (13 table lookups, no tree). With a threshold of 2 cells it misses only links
  between voxels two cells apart with an empty cell between them, i.e. across a gap, so it
  can only split what ``"radius"`` joins, never join more; it is the fast choice.

Components come from ``scipy.sparse.csgraph.connected_components``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from lsn.config import field
from lsn.errors import InputError
from lsn.voxel_grid import NeighbourPairs


@dataclass(frozen=True)
class ClusteringConfig:
    """Euclidean clustering per layer."""

    threshold: float = field(0.06, description="link distance (m); the paper uses 2 x grid size")
    min_size: int = field(10, description="points (voxels) a cluster needs; smaller ones are dropped")
    method: Literal["radius", "grid"] = field("radius", description="exact radius graph (cKDTree) or 26-neighbour voxel links")

    def __post_init__(self) -> None:
        if not self.threshold > 0:
            raise InputError(f"ClusteringConfig.threshold must be > 0, got {self.threshold}")
        if self.min_size < 1:
            raise InputError(f"ClusteringConfig.min_size must be >= 1, got {self.min_size}")


def cluster_layers(
    points: np.ndarray,
    layers: np.ndarray,
    config: ClusteringConfig = ClusteringConfig(),
    *,
    pairs: NeighbourPairs | None = None,
) -> tuple[np.ndarray, int]:
    """Cluster the points of each layer separately.

    Parameters
    ----------
    points : ndarray of shape (m, 3)
    layers : ndarray of shape (m,) int
        Layer of each point; points of different layers are never linked.
    pairs : NeighbourPairs, optional
        26-neighbour voxel pairs (:func:`lsn.voxel_grid.neighbour_pairs`); required by ``method="grid"``.

    Returns
    -------
    labels : ndarray of shape (m,) int64
        Cluster of each point, ``-1`` for points of too-small components. Clusters are
        numbered ``0 .. n_clusters-1`` by increasing layer, then by first point.
    n_clusters : int
    """
    p = np.asarray(points, dtype=np.float64)
    m = len(p)
    layers = np.asarray(layers, dtype=np.int64)
    if layers.shape != (m,):
        raise InputError(f"cluster_layers: layers must have shape ({m},), got {layers.shape}")
    if m == 0:
        return np.zeros(0, dtype=np.int64), 0
    if config.method == "radius":
        pairs = cKDTree(p).query_pairs(config.threshold, output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
    else:
        if pairs is None:
            raise InputError("clustering method 'grid' needs the voxel neighbour pairs")
        close = pairs.d2 <= config.threshold * config.threshold
        i, j = pairs.i[close], pairs.j[close]
    same = layers[i] == layers[j]
    i, j = i[same], j[same]
    graph = csr_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(m, m))
    _, comp = connected_components(graph, directed=True, connection="weak")  # = undirected components
    sizes = np.bincount(comp)
    big = sizes >= config.min_size
    # number the kept components by (layer, first point)
    _, first = np.unique(comp, return_index=True)  # first point of each component
    kept = np.flatnonzero(big)
    order = kept[np.lexsort((first[kept], layers[first[kept]]))]
    new = np.full(len(sizes), -1, dtype=np.int64)
    new[order] = np.arange(len(order))
    return new[comp], len(order)
