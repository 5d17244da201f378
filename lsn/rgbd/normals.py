"""Local surface normals: a plane fitted (PCA) to each point's neighbourhood.

Computed on the whole subsampled cloud *before* segmentation, as the paper requires (a
point on a cluster border keeps its true neighbours). Each normal is the eigenvector of the
smallest eigenvalue of the neighbourhood covariance, turned towards the sensor.

Three neighbourhoods (``NormalsConfig.method``):

* ``"knn"``: the ``k`` nearest neighbours (scipy ``cKDTree``), the paper's definition;
* ``"open3d"``: the same k-nearest-neighbour PCA done by Open3D's ``estimate_normals``;
* ``"grid"``: the occupied cells of the 3x3x3 block of voxels around the point's voxel
  (no tree: a table lookup per offset). On a voxel-subsampled cloud that is the set of
  neighbours within about 1.5 cells, which is what k ~ 9-10 nearest neighbours cover on a
  surface; it is the fast choice.

Far from a structured-light sensor (a Kinect v1 or Asus Xtion) the surface is a stack of flat depth
planes, 2.9 mm x r^2 apart (5 cm at 4.2 m, 6 cm at 4.6 m): beyond about 4 m the 3x3x3 block of a
voxel holds only its own plane, and every normal there faces the sensor whatever the surface's
true slope (a person looks like a cupboard door). ``range_step`` (the sensor's depth step per
squared metre of range; 0: off) widens the neighbourhood of a voxel whose depth step exceeds
``far_step`` to every voxel within ``far_radius`` in its 5x5x5 block, which spans the neighbouring
planes and so recovers the slope; the nearer voxels keep their normals exactly.

The eigenvector is found in closed form for all points at once (trigonometric eigenvalues
of a symmetric 3x3 matrix, then the widest cross product of two rows of ``C - lambda I``),
which is far faster than a batched ``numpy.linalg.eigh``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from lsn.config import field
from lsn.errors import InputError
from lsn.voxel_grid import NeighbourPairs, shell_pairs


@dataclass(frozen=True)
class NormalsConfig:
    """Local surface normal estimation."""

    method: Literal["knn", "open3d", "grid"] = field("knn", description="neighbourhood: k nearest (scipy), Open3D kNN, or 3x3x3 voxel block")
    k: int = field(10, description="neighbours of the plane fit (knn, open3d), the point included")
    min_neighbours: int = field(3, description="grid: fewer occupied neighbours than this gives the normal (0, 0, 0)")
    range_step: float = field(
        0.0, description="grid: sensor's depth step per squared metre of range (m/m^2; Kinect v1 ~0.0029); 0: off"
    )
    far_step: float = field(0.046, description="grid: voxels whose depth step exceeds this (m) fit over their 5x5x5 block")
    far_radius: float = field(0.075, description="grid: the 5x5x5 block's voxels within this distance (m) count")

    def __post_init__(self) -> None:
        if self.k < 3:
            raise InputError(f"NormalsConfig.k must be >= 3, got {self.k}")
        if self.range_step < 0 or not self.far_step > 0 or not self.far_radius > 0:
            raise InputError(
                f"NormalsConfig: need range_step >= 0, far_step > 0 and far_radius > 0, got {self.range_step}, "
                f"{self.far_step}, {self.far_radius}"
            )


def estimate_normals(
    points: np.ndarray,
    viewpoint: np.ndarray,
    config: NormalsConfig = NormalsConfig(),
    *,
    pairs: NeighbourPairs | None = None,
    shell: NeighbourPairs | None = None,
    cells: np.ndarray | None = None,
) -> np.ndarray:
    """Unit normals of ``points``, turned towards ``viewpoint``.

    Parameters
    ----------
    points : ndarray of shape (m, 3)
    viewpoint : ndarray of shape (3,)
        The sensor position in the points' frame.
    config : NormalsConfig
    pairs : NeighbourPairs, optional
        The 26-neighbour voxel pairs (:func:`lsn.voxel_grid.neighbour_pairs`); required by
        ``method="grid"``.
    shell : NeighbourPairs, optional
        :func:`lsn.voxel_grid.shell_pairs` of (at least) the far voxels, for ``method="grid"`` with
        ``range_step > 0`` (computed here from ``cells`` when not given).
    cells : ndarray of shape (m, 3) int64, optional
        The voxels' integer cells (:class:`lsn.voxel_grid.Voxels`), for ``range_step > 0`` without ``shell``.

    Returns
    -------
    ndarray of shape (m, 3)
        Unit normals; (0, 0, 0) where the neighbourhood is too small for a plane.
    """
    p = np.asarray(points, dtype=np.float64)
    m = len(p)
    if m == 0:
        return np.zeros((0, 3))
    if config.method == "open3d":
        normals = _open3d_normals(p, config.k)
    elif config.method == "knn":
        k = min(config.k, m)
        _, nb = cKDTree(p).query(p, k=k, workers=-1)
        normals = _knn_normals(p, nb.reshape(m, k))
    else:
        if pairs is None:
            raise InputError("normals method 'grid' needs the voxel neighbour pairs")
        far = None
        if config.range_step > 0:
            r2 = sum((p[:, j] - float(viewpoint[j])) ** 2 for j in range(3))
            far = config.range_step * r2 > config.far_step
            if not far.any():
                far = None
            elif shell is None:
                if cells is None:
                    raise InputError("normals: range_step > 0 needs the voxel cells or their shell pairs")
                shell = shell_pairs(p, np.asarray(cells, dtype=np.int64), far)
        normals, count = _pair_normals(m, pairs, None if far is None else (shell, far, config.far_radius))
        normals[count < config.min_neighbours] = 0.0
    # orient towards the sensor
    vp = np.asarray(viewpoint, dtype=np.float64)
    dot = sum(normals[:, j] * (vp[j] - p[:, j]) for j in range(3))
    normals *= np.where(dot < 0, -1.0, 1.0)[:, None]
    return normals


def _knn_normals(p: np.ndarray, nb: np.ndarray) -> np.ndarray:
    """PCA normals over the neighbour lists ``nb`` (m, k), displacements from each point."""
    inv = 1.0 / nb.shape[1]
    d = []
    for j in range(3):
        c = np.ascontiguousarray(p[:, j])
        d.append(np.take(c, nb) - c[:, None])  # displacement from the point: no cancellation
    dx, dy, dz = d
    sx, sy, sz = dx.sum(1) * inv, dy.sum(1) * inv, dz.sum(1) * inv
    a11 = (dx * dx).sum(1) * inv - sx * sx
    a22 = (dy * dy).sum(1) * inv - sy * sy
    a33 = (dz * dz).sum(1) * inv - sz * sz
    a12 = (dx * dy).sum(1) * inv - sx * sy
    a13 = (dx * dz).sum(1) * inv - sx * sz
    a23 = (dy * dz).sum(1) * inv - sy * sz
    return smallest_eigenvectors(a11, a22, a33, a12, a13, a23)


def _pair_normals(
    m: int, pairs: NeighbourPairs, far: tuple[NeighbourPairs, np.ndarray, float] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """PCA normals over each voxel and its occupied 26 neighbours, accumulated over pairs.

    A pair (i, j) with displacement d = p_j - p_i adds +d to i's first moment and -d to j's,
    and d d^T to both second moments (about the point itself: no cancellation).

    ``far = (shell, is_far, radius)`` adds the shell pairs within ``radius`` to the moments of
    their far ends only (``is_far``), so that a near voxel's neighbourhood stays its 26 cells.
    """
    i, j = pairs.i, pairs.j
    dx, dy, dz = pairs.d[:, 0], pairs.d[:, 1], pairs.d[:, 2]
    count = 1.0 + np.bincount(i, minlength=m) + np.bincount(j, minlength=m)
    extra = None
    if far is not None:  # the shell pairs, on their own (small) arrays: i always far, j where it is far too
        shell, is_far, radius = far
        near = np.flatnonzero(shell.d2 <= radius * radius)
        si, sj = shell.i[near], shell.j[near]
        both = np.flatnonzero(is_far[sj])
        sd = shell.d[near]
        extra = (si, sj[both], sd[:, 0], sd[:, 1], sd[:, 2], both)
        count += np.bincount(si, minlength=m) + np.bincount(extra[1], minlength=m)
    inv = 1.0 / count

    def moment(w: np.ndarray, sign: float, ws: np.ndarray | None) -> np.ndarray:
        out = np.bincount(i, weights=w, minlength=m) + sign * np.bincount(j, weights=w, minlength=m)
        if extra is not None:
            out += np.bincount(extra[0], weights=ws, minlength=m) + sign * np.bincount(extra[1], weights=ws[extra[5]], minlength=m)
        return out * inv

    def first(k: int) -> np.ndarray:
        return moment((dx, dy, dz)[k], -1.0, None if extra is None else extra[2 + k])

    def second(a: int, b: int) -> np.ndarray:
        d, e = (dx, dy, dz), (None,) * 3 if extra is None else extra[2:5]
        return moment(d[a] * d[b], 1.0, None if extra is None else e[a] * e[b])

    sx, sy, sz = first(0), first(1), first(2)
    a11 = second(0, 0) - sx * sx
    a22 = second(1, 1) - sy * sy
    a33 = second(2, 2) - sz * sz
    a12 = second(0, 1) - sx * sy
    a13 = second(0, 2) - sx * sz
    a23 = second(1, 2) - sy * sz
    return smallest_eigenvectors(a11, a22, a33, a12, a13, a23), count


def smallest_eigenvectors(
    a11: np.ndarray, a22: np.ndarray, a33: np.ndarray, a12: np.ndarray, a13: np.ndarray, a23: np.ndarray
) -> np.ndarray:
    """Unit eigenvector of the smallest eigenvalue of many symmetric 3x3 matrices.

    Parameters
    ----------
    a11, a22, a33, a12, a13, a23 : ndarray of shape (m,)
        The six distinct entries of each matrix.

    Returns
    -------
    ndarray of shape (m, 3)
        (0, 0, 0) where the matrix is (numerically) a multiple of the identity or zero.
    """
    q = (a11 + a22 + a33) / 3.0
    p1 = a12 * a12 + a13 * a13 + a23 * a23
    b11, b22, b33 = a11 - q, a22 - q, a33 - q
    p2 = b11 * b11 + b22 * b22 + b33 * b33 + 2.0 * p1
    pp = np.sqrt(p2 / 6.0)
    safe = np.where(pp > 0, pp, 1.0)
    # r = det((A - qI) / p) / 2
    det = b11 * (b22 * b33 - a23 * a23) - a12 * (a12 * b33 - a23 * a13) + a13 * (a12 * a23 - b22 * a13)
    r = np.clip(det / (2.0 * safe**3), -1.0, 1.0)
    phi = np.arccos(r) / 3.0
    lam = q + 2.0 * pp * np.cos(phi + 2.0 * np.pi / 3.0)  # smallest eigenvalue
    # rows of A - lam I: r0 = (d1, a12, a13), r1 = (a12, d2, a23), r2 = (a13, a23, d3); the
    # eigenvector is orthogonal to all of them: take the longest of their cross products
    d1, d2, d3 = a11 - lam, a22 - lam, a33 - lam
    c01 = (a12 * a23 - a13 * d2, a13 * a12 - d1 * a23, d1 * d2 - a12 * a12)  # r0 x r1
    c02 = (a12 * d3 - a13 * a23, a13 * a13 - d1 * d3, d1 * a23 - a12 * a13)  # r0 x r2
    c12 = (d2 * d3 - a23 * a23, a23 * a13 - a12 * d3, a12 * a23 - d2 * a13)  # r1 x r2
    n01 = c01[0] ** 2 + c01[1] ** 2 + c01[2] ** 2
    n02 = c02[0] ** 2 + c02[1] ** 2 + c02[2] ** 2
    n12 = c12[0] ** 2 + c12[1] ** 2 + c12[2] ** 2
    use01 = n01 >= n02
    nbest = np.where(use01, n01, n02)
    use12 = n12 > nbest
    nbest = np.where(use12, n12, nbest)
    best = np.empty((len(q), 3))
    for k in range(3):
        best[:, k] = np.where(use12, c12[k], np.where(use01, c01[k], c02[k]))
    scale = (q * q) ** 2 * 1e-14 + 1e-300  # relative: |row x row|^2 ~ q^4; below is "no defined normal"
    good = (nbest > scale) & (pp > 0)
    out = np.zeros_like(best)
    np.divide(best, np.sqrt(nbest)[:, None], out=out, where=good[:, None])  # (no row gathers)
    return out


def _open3d_normals(p: np.ndarray, k: int) -> np.ndarray:
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(knn=k), fast_normal_computation=True)
    return np.asarray(pc.normals).copy()
