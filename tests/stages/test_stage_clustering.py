"""Clustering per layer: 10 cm apart stays two at 6 cm; layers never join; small ones dropped."""

import numpy as np
import pytest

from lsn.clustering import ClusteringConfig, cluster_layers
from lsn.voxel_grid import VoxelGrid


def _patch(x0: float, z0: float, n: int = 6, step: float = 0.03) -> np.ndarray:
    g = np.arange(n) * step
    return np.stack(np.meshgrid(x0 + g, [0.0], z0 + g[:4], indexing="ij"), -1).reshape(-1, 3) + 0.015


@pytest.mark.parametrize("method", ["radius", "grid"])
def test_two_patches_10cm_apart_stay_two(method):
    a = _patch(0.0, 0.0)
    b = _patch(a[:, 0].max() + 0.10 - 0.015, 0.0)  # 10 cm gap between the nearest points
    c = _patch(0.0, 0.3)[:3]  # 3 points in another layer: too small
    pts = np.concatenate([a, b, c])
    grid = VoxelGrid()
    vox = grid(pts)
    layers = (vox.centroids[:, 2] >= 0.25).astype(int)
    labels, n = cluster_layers(vox.centroids, layers, ClusteringConfig(0.06, min_size=5, method=method), pairs=grid.pairs(vox))
    assert n == 2
    lab_pts = labels[vox.inverse]
    assert len(set(lab_pts[: len(a)])) == 1 and len(set(lab_pts[len(a) : len(a) + len(b)])) == 1
    assert lab_pts[0] != lab_pts[len(a)]
    assert np.all(lab_pts[len(a) + len(b) :] == -1)


def test_layers_are_never_joined():
    pts = np.array([[0.0, 0, 0.24], [0.0, 0, 0.26], [0.01, 0, 0.24], [0.01, 0, 0.26]])
    labels, n = cluster_layers(pts, np.array([0, 1, 0, 1]), ClusteringConfig(0.06, min_size=1))
    assert n == 2
    assert labels[0] == labels[2] != labels[1] == labels[3]
