"""Voxel grid: a known lattice gives known centroids, counts and inverse."""

import numpy as np

from lsn.voxel_grid import VoxelConfig, VoxelGrid, neighbour_pairs


def test_lattice_of_8_points_per_cell():
    # 1 cm lattice, 6 x 6 x 3 points, in 3 cm cells: 2 x 2 x 1 cells of 27 / 27 / ... points
    g = np.arange(6) * 0.01 + 0.005
    pts = np.stack(np.meshgrid(g, g, g[:3], indexing="ij"), -1).reshape(-1, 3)
    grid = VoxelGrid(VoxelConfig(size=0.03))
    vox = grid(pts)
    assert len(vox.centroids) == 4
    np.testing.assert_array_equal(np.sort(vox.counts), [27, 27, 27, 27])
    expected = {(0, 0, 0): (0.015, 0.015, 0.015), (1, 0, 0): (0.045, 0.015, 0.015),
                (0, 1, 0): (0.015, 0.045, 0.015), (1, 1, 0): (0.045, 0.045, 0.015)}
    for cell, centroid in zip(map(tuple, vox.cells), vox.centroids):
        np.testing.assert_allclose(centroid, expected[cell], atol=1e-12)
    # every point's voxel holds it
    np.testing.assert_array_equal(vox.cells[vox.inverse], np.floor(pts / 0.03).astype(int))
    # the reused table gives the same answer on a second, different cloud and back
    grid(pts + 1.0)
    again = grid(pts)
    np.testing.assert_array_equal(again.inverse, vox.inverse)


def test_empty_and_negative_coordinates():
    grid = VoxelGrid()
    assert len(grid(np.zeros((0, 3))).centroids) == 0
    pts = np.array([[-0.001, -0.001, 0.0], [0.001, 0.001, 0.0], [-0.002, -0.002, 0.0]])
    vox = grid(pts)
    assert len(vox.centroids) == 2
    assert vox.inverse[0] == vox.inverse[2] != vox.inverse[1]


def test_neighbour_pairs_of_a_row_of_cells():
    cells = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [5, 0, 0]])
    cent = (cells + 0.5) * 0.03
    pr = neighbour_pairs(cent, cells)
    got = sorted(tuple(sorted(p)) for p in zip(pr.i.tolist(), pr.j.tolist()))
    assert got == [(0, 1), (1, 2)]
    np.testing.assert_allclose(pr.d2, 0.03**2)
