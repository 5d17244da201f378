"""Depth images and the pinhole back-projection of a depth image into a camera-frame cloud.

Camera frame: x right, y down, z forward (metres), as the Kinect and the simulator use.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.geometry import KINECT_V1, CameraIntrinsics
from lsn.io.images import open_image

__all__ = ["depth_to_cloud", "read_depth_image"]


def depth_to_cloud(
    depth: np.ndarray,
    intrinsics: CameraIntrinsics = KINECT_V1,
    *,
    depth_scale: float = 1.0,
    organized: bool = True,
) -> np.ndarray:
    """Back-project a depth image through pinhole intrinsics.

    Parameters
    ----------
    depth : ndarray of shape (intrinsics.height, intrinsics.width)
        Depth along z per pixel, in units of ``depth_scale`` metres (e.g. millimetres
        with ``depth_scale=0.001``). 0, NaN, inf and negative values mean no return.
    intrinsics : CameraIntrinsics
        The camera's pinhole model (default :data:`lsn.geometry.KINECT_V1`: 640x480, 525 px, centre 319.5, 239.5).
    depth_scale : float
        Metres per depth unit.
    organized : bool
        True: (h, w, 3) with NaN at pixels without a return; False: (n, 3) of the valid pixels
        in row-major order.

    Returns
    -------
    ndarray of shape (h, w, 3) or (n, 3), float64
        x = (u - cx) z / fx, y = (v - cy) z / fy, z, in metres.
    """
    d = np.asarray(depth)
    if d.ndim != 2 or not np.issubdtype(d.dtype, np.number):
        raise InputError(f"depth must be a numeric (h, w) image, got {d.dtype} {d.shape}")
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(f"intrinsics must be a lsn.geometry.CameraIntrinsics, got {type(intrinsics).__name__}")
    if d.shape != intrinsics.shape:
        raise InputError(
            f"depth image is {d.shape[1]}x{d.shape[0]} px but the intrinsics are for {intrinsics.width}x{intrinsics.height}"
        )
    if not np.isfinite(depth_scale) or depth_scale <= 0:
        raise InputError(f"depth_scale must be finite and > 0, got {depth_scale}")
    fx, fy, cx, cy = intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy
    z = d.astype(np.float64) * float(depth_scale)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > 0)
    z = np.where(ok, z, np.nan)
    h, w = z.shape
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    cloud = np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=-1)
    if organized:
        return cloud
    return cloud[ok]


def read_depth_image(path: str | os.PathLike[str], scale: float = 0.001) -> np.ndarray:
    """Read a single-channel depth image (16-bit PNG in millimetres, as Kinect tools save) in metres.

    Parameters
    ----------
    path : str or PathLike
        A 16-bit (or 8/32-bit) single-channel image Pillow can read (PNG, TIFF).
    scale : float
        Metres per stored unit (0.001 for millimetres).

    Returns
    -------
    ndarray of shape (h, w), float64
        Depth in metres; NaN where the stored value is 0 (no return).

    Raises
    ------
    DataFileError
        Missing, unreadable or truncated file, an image with colour channels, or more than
        :data:`lsn.limits.MAX_PIXELS` pixels.
    """

    p = Path(path)
    if not np.isfinite(scale) or scale <= 0:
        raise InputError(f"scale must be finite and > 0, got {scale}")
    if not p.is_file() and not p.is_dir():
        raise DataFileError(f"{p}: no such file")
    with open_image(p) as img:
        if img.mode not in ("I;16", "I;16B", "I;16L", "I", "L", "F"):
            raise DataFileError(f"{p}: a depth image must have one channel; this one is mode {img.mode}")
        try:
            raw = np.array(img)
        except (OSError, ValueError) as err:
            raise DataFileError(f"{p}: cannot read the image, truncated or corrupt? ({err})") from err
    depth = raw.astype(np.float64) * scale
    depth[raw == 0] = np.nan
    return depth
