"""Connected components of the voxel grid and the paper's candidate gates."""

from __future__ import annotations

import numpy as np

from lsn.voxel.clustering import ClusterConfig, candidate_clusters, cluster_voxels, is_candidate
from lsn.voxel.merge import VoxelCloud

VS = 0.04


def _cloud(boxes: list[tuple[tuple[int, int, int], tuple[int, int, int]]], shape=(80, 80, 60)) -> VoxelCloud:
    grid = np.zeros(shape)
    for lo, hi in boxes:
        grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = 1.0
    return VoxelCloud(grid, np.zeros(3), VS)


def test_components_boxes_and_diagonal_connectivity():
    # Two 3x3x3 cubes touching only at a corner are one cluster with 26-connectivity, two with 6.
    cloud = _cloud([((10, 10, 10), (13, 13, 13)), ((13, 13, 13), (16, 16, 16)), ((40, 40, 0), (45, 46, 50))])
    clusters = cluster_voxels(cloud, ClusterConfig(connectivity=3))
    assert sorted(c.n_voxels for c in clusters) == [54, 1500]
    tall = max(clusters, key=lambda c: c.n_voxels)
    np.testing.assert_allclose(tall.box_min, [1.6, 1.6, 0.0])
    np.testing.assert_allclose(tall.box_max, [1.8, 1.84, 2.0])
    np.testing.assert_allclose(tall.center, [1.7, 1.72, 1.0])
    assert len(cluster_voxels(cloud, ClusterConfig(connectivity=1))) == 3


def test_gates_height_width_floor_gap():
    cfg = ClusterConfig()
    person = ((10, 10, 1), (20, 17, 45))  # 0.40 x 0.28 x 1.76 m, bottom 0.04 m
    too_short = ((30, 10, 0), (40, 20, 10))  # 0.40 m high
    too_tall = ((50, 10, 0), (55, 15, 55))  # 2.20 m high
    floating = ((10, 40, 8), (20, 50, 40))  # bottom 0.32 m above the floor
    too_wide = ((25, 30, 0), (78, 35, 40))  # 2.12 m in x
    too_thin = ((60, 60, 0), (64, 64, 40))  # 0.16 x 0.16 m
    cloud = _cloud([person, too_short, too_tall, floating, too_wide, too_thin])
    clusters = cluster_voxels(cloud, cfg)
    assert len(clusters) == 6
    cands = candidate_clusters(cloud, cfg)
    assert len(cands) == 1
    np.testing.assert_allclose(cands[0].size, [0.40, 0.28, 1.76])
    # The gates are configurable: allow floating clusters.
    relaxed = ClusterConfig(max_floor_gap=0.4)
    assert sum(is_candidate(c, relaxed) for c in clusters) == 2


def test_small_clusters_are_dropped_and_the_box_array_holds_intensities():
    grid = np.zeros((20, 20, 20))
    grid[1, 1, 1] = 5.0  # a single noisy voxel
    grid[5:8, 5:7, 2:10] = 2.0
    grid[6, 6, 9] = 7.0
    clusters = cluster_voxels(VoxelCloud(grid, np.zeros(3), VS), ClusterConfig(min_voxels=2))
    assert len(clusters) == 1
    box = clusters[0].box()
    assert box.shape == (3, 2, 8)
    assert box[1, 1, 7] == 7.0 and box.sum() == 2.0 * 47 + 7.0
