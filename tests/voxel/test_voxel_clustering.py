"""Connected components of the voxel grid and the paper's candidate gates."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from lsn.voxel.clustering import ClusterConfig, candidate_clusters, candidate_mask, cluster_voxels, is_candidate
from lsn.voxel.merge import VoxelCloud
from lsn.voxel_grid import CleanTable

VS = 0.04


def _cloud(boxes: list[tuple[tuple[int, int, int], tuple[int, int, int]]], shape=(80, 80, 60)) -> VoxelCloud:
    grid = np.zeros(shape)
    for lo, hi in boxes:
        grid[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]] = 1.0
    return VoxelCloud.from_grid(grid, np.zeros(3), VS)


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
    clusters = cluster_voxels(VoxelCloud.from_grid(grid, np.zeros(3), VS), ClusterConfig(min_voxels=2))
    assert len(clusters) == 1
    box = clusters[0].box()
    assert box.shape == (3, 2, 8)
    assert box[1, 1, 7] == 7.0 and box.sum() == 2.0 * 47 + 7.0


def _labels_by_voxel(clusters, shape):
    out = np.full(shape, -1)
    for k, c in enumerate(clusters):
        out[c.indices[:, 0], c.indices[:, 1], c.indices[:, 2]] = k
    return out


@pytest.mark.parametrize("connectivity", [1, 2, 3])
def test_components_are_those_of_dense_labelling_at_every_connectivity(connectivity):
    # A random sparse grid (clusters touching the grid's faces included): the sparse table-based
    # components must be exactly those of scipy.ndimage.label with the same neighbourhood.
    rng = np.random.default_rng(connectivity)
    grid = np.where(rng.random((30, 25, 20)) < 0.18, rng.uniform(0.5, 2.0, (30, 25, 20)), 0.0)
    ref, n_ref = ndimage.label(grid > 0, ndimage.generate_binary_structure(3, connectivity))
    table = CleanTable()
    # Once on another cloud first: the reused table must come back clean.
    cluster_voxels(_cloud([((1, 1, 1), (5, 5, 5))], shape=(30, 25, 20)), ClusterConfig(), table)
    clusters = cluster_voxels(VoxelCloud.from_grid(grid, np.zeros(3), VS), ClusterConfig(connectivity=connectivity,
                                                                                min_voxels=1), table)
    assert len(clusters) == n_ref
    ours = _labels_by_voxel(clusters, grid.shape)
    occupied = grid > 0
    # The same partition: a one-to-one map between our labels and ndimage's.
    pairs = np.unique(np.column_stack([ours[occupied], ref[occupied]]), axis=0)
    assert len(pairs) == n_ref
    assert np.array_equal(table.buf, np.full(table.buf.size, -1, dtype=np.int32))
    # Ordered by first voxel (lowest flat index), intensities carried along.
    firsts = [np.ravel_multi_index(tuple(c.indices[0]), grid.shape) for c in clusters]
    assert firsts == sorted(firsts)
    assert sum(c.intensity.sum() for c in clusters) == pytest.approx(grid.sum())


def test_candidate_mask_agrees_with_is_candidate_one_by_one():
    boxes = [((10, 10, 1), (20, 17, 45)), ((30, 10, 0), (40, 20, 10)), ((50, 10, 0), (55, 15, 55)),
             ((10, 40, 8), (20, 50, 40)), ((25, 30, 0), (78, 35, 40)), ((60, 60, 0), (64, 64, 40)),
             ((62, 40, 5), (67, 45, 17))]  # the last: 0.48 m high, bottom 0.20 m (two gates at their edge)
    clusters = cluster_voxels(_cloud(boxes), ClusterConfig())
    cfg = ClusterConfig(min_height=0.48)
    mask = candidate_mask(clusters, cfg)
    # Clusters by first voxel: person, floating, too wide, too short, too tall, too thin, the edge case.
    assert mask.tolist() == [True, False, False, False, False, False, True]
    assert mask.tolist() == [is_candidate(c, cfg) for c in clusters]
    assert candidate_mask([], cfg).shape == (0,)


def _person(x0: int, y0: int = 20) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """A blocky person: a body 0.32 x 0.24 m up to the shoulders (1.44 m) and a 0.16 m head up to 1.76 m."""
    return [((x0, y0, 0), (x0 + 8, y0 + 6, 36)), ((x0 + 2, y0 + 1, 36), (x0 + 6, y0 + 5, 44))]


def test_touching_people_are_cut_between_their_heads():
    cloud = _cloud(_person(10) + _person(18))  # shoulder to shoulder: one connected cluster 0.64 m wide
    paper = ClusterConfig(split_width=0.0)
    assert len(cluster_voxels(cloud, paper)) == 1  # the paper: no split
    parts = cluster_voxels(cloud, ClusterConfig())  # the default cuts clusters wider than 0.6 m
    assert ClusterConfig().split_width == 0.6
    assert len(parts) == 2
    np.testing.assert_allclose(sorted(p.center[0] for p in parts), [0.56, 0.88], atol=0.02)
    assert sum(p.n_voxels for p in parts) == cluster_voxels(cloud, paper)[0].n_voxels
    assert all(np.isclose(p.box_max[2], 1.76) for p in parts)  # each part keeps its head
    # four in a row, each 0.32 m from the next: four parts
    assert len(cluster_voxels(_cloud(sum((_person(4 + 8 * k) for k in range(4)), [])), ClusterConfig(split_width=0.6))) == 4


def test_one_body_is_not_cut_at_a_carried_box_or_beside_a_desk():
    cfg = ClusterConfig(split_width=0.6)
    box = _cloud(_person(10) + [((18, 21, 28), (28, 25, 32))])  # a box held before the chest, its top 1.28 m high
    desk = _cloud(_person(10) + [((18, 14, 0), (40, 32, 19))])  # a desk 0.76 m high against the person
    for cloud in (box, desk):
        (one,) = cluster_voxels(cloud, ClusterConfig(split_width=0.0))
        assert one.size[0] > 0.6
        assert len(cluster_voxels(cloud, cfg)) == 1
    # two tops closer than head_separation are one person's (0.2 m apart here)
    close = _cloud(_person(10) + [((18, 20, 0), (26, 26, 36)), ((18, 21, 36), (20, 25, 44))])
    assert len(cluster_voxels(close, ClusterConfig(split_width=0.6, head_separation=0.3))) == 1
