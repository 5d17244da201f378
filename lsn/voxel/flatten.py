"""Point cluster flattening (section 2.2 of the paper): a cluster -> two grey images.

A pixel of the xz image is the sum of the cluster's voxel intensities along y
(Eq. 1), a pixel of the yz image the sum along x. The image spans the cluster's
voxel box exactly (one pixel per 4 cm voxel), is min-max scaled to [0, 1] and
flipped so that up is up: row 0 is the top of the cluster, column 0 its smallest
x (xz) or y (yz). This is the layout of the real images in
``voxel/dybedal/{Human,NotHuman}``, so one classifier serves both.
"""

from __future__ import annotations

import numpy as np

from lsn.errors import InputError
from lsn.voxel.clustering import Cluster


def scale_image(image: np.ndarray) -> np.ndarray:
    """Min-max scale to [0, 1] (float64); a constant image becomes 1 where positive, else 0."""
    img = np.asarray(image, dtype=np.float64)
    lo, hi = float(img.min()), float(img.max())
    if hi > lo:
        return (img - lo) / (hi - lo)
    return (img > 0).astype(np.float64)


def flatten_box(box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flatten a (nx, ny, nz) intensity box onto the xz and yz planes.

    Parameters
    ----------
    box : ndarray of shape (nx, ny, nz)
        Voxel intensities of one cluster (0 outside it), z up.

    Returns
    -------
    xz : ndarray of shape (nz, nx)
        Sum over y, scaled to [0, 1]; row 0 is the top (largest z).
    yz : ndarray of shape (nz, ny)
        Sum over x, scaled to [0, 1]; row 0 is the top.
    """
    box = np.asarray(box, dtype=np.float64)
    if box.ndim != 3 or min(box.shape) < 1:
        raise InputError(f"box must be a non-empty 3-D array, got shape {box.shape}")
    xz = box.sum(axis=1).T[::-1]
    yz = box.sum(axis=0).T[::-1]
    return scale_image(xz), scale_image(yz)


def flatten_cluster(cluster: Cluster) -> tuple[np.ndarray, np.ndarray]:
    """The xz (nz, nx) and yz (nz, ny) images of ``cluster`` (see :func:`flatten_box`).

    Only the cluster's own voxels count: other clusters reaching into its box are ignored.
    """
    return flatten_box(cluster.box())


def to_uint8(image: np.ndarray) -> np.ndarray:
    """A [0, 1] image as 8-bit grey (as stored in the real JPEGs)."""
    return np.clip(np.rint(np.asarray(image) * 255.0), 0, 255).astype(np.uint8)
