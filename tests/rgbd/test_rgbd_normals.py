"""Normals: a plane's normals are its normal, turned towards the sensor; a cylinder's are radial."""

import numpy as np
import pytest

from lsn.rgbd.normals import NormalsConfig, estimate_normals, smallest_eigenvectors
from lsn.voxel_grid import VoxelGrid


def _tilted_plane(n_side: int = 60):
    rng = np.random.default_rng(0)
    normal = np.array([0.3, -0.2, 1.0])
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0, 0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = rng.uniform(-0.6, 0.6, (2, n_side * n_side))
    pts = a[:, None] * u + b[:, None] * v + np.array([0.0, 0.0, 1.0])
    return pts, normal


@pytest.mark.parametrize("method", ["knn", "open3d", "grid"])
def test_plane_normals_equal_the_plane_normal_towards_the_sensor(method):
    pts, normal = _tilted_plane()
    grid = VoxelGrid()
    vox = grid(pts)
    sensor = np.array([0.0, 0.0, 3.0])  # above the plane: normals must point up
    nrm = estimate_normals(vox.centroids, sensor, NormalsConfig(method=method), pairs=grid.pairs(vox))
    ok = np.linalg.norm(nrm, axis=1) > 0.5
    assert ok.mean() > 0.95
    cos = nrm[ok] @ normal
    assert np.median(cos) > 0.999
    assert (cos > 0.95).mean() > 0.97


def test_cylinder_normals_are_horizontal_and_radial():
    rng = np.random.default_rng(1)
    phi = rng.uniform(-np.pi / 2, np.pi / 2, 6000)
    z = rng.uniform(0, 1.0, 6000)
    pts = np.c_[2.0 - 0.2 * np.cos(phi), 0.2 * np.sin(phi), z]  # front half seen from the origin
    nrm = estimate_normals(pts, np.array([0.0, 0.0, 0.5]), NormalsConfig(method="knn", k=10))
    radial = np.c_[-np.cos(phi), np.sin(phi), np.zeros_like(phi)]
    assert np.median(np.abs(nrm[:, 2])) < 0.05
    assert np.median(np.einsum("ij,ij->i", nrm, radial)) > 0.98


def test_closed_form_eigenvector_matches_eigh():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(500, 3, 3))
    c = a @ a.transpose(0, 2, 1)
    got = smallest_eigenvectors(c[:, 0, 0], c[:, 1, 1], c[:, 2, 2], c[:, 0, 1], c[:, 0, 2], c[:, 1, 2])
    _, vecs = np.linalg.eigh(c)
    cos = np.abs(np.einsum("ij,ij->i", got, vecs[:, :, 0]))
    assert np.all(cos > 0.9999)
