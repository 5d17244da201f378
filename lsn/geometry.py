"""Poses, rigid transforms and pinhole camera intrinsics: the geometry every layer shares.

A *pose* is a 4x4 homogeneous rigid transform ``T`` (float64) taking points of one frame
into another: ``p_to = T[:3, :3] @ p_from + T[:3, 3]``; its rotation part is orthonormal
with determinant +1 (no scale, shear or reflection) and its last row is exactly ``0 0 0 1``.
:func:`validate_pose` is the one check of that rule in lsn; every detector, reader and
sensor model calls it, so a pose refused by one is refused by all, with the same message.

A camera frame is the optical frame of a depth camera: x right, y down, z forward (metres);
:class:`CameraIntrinsics` maps it to pixels, with pixel centres at integer coordinates.

This module is on the ground floor: it imports only :mod:`lsn.errors`, :mod:`lsn.config`
and numpy.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.limits import MAX_PIXELS

POSE_TOLERANCE = 1e-4
"""Largest entry of ``|R R^T - I|`` a pose's rotation ``R`` may have.

Poses come from float32 tf messages (about 1e-7 off), calibration files and hand-typed matrices
with four decimals (a 27 deg pitch written as 0.8910 / 0.4540 is 1e-5 off): all of those pass. A
scale or shear of 1e-4 or more (0.01 %) is refused: it is a wrong matrix, not a rounded one."""

_EYE3 = np.eye(3)


def validate_pose(pose: np.ndarray, name: str = "pose") -> np.ndarray:
    """Check that ``pose`` is a rigid 4x4 transform and return a float64 copy of it.

    Parameters
    ----------
    pose : array_like of shape (4, 4)
        Real numbers (integer or floating point).
    name : str
        What the pose is, for the error message (``"poses[2]"``, ``"laser_to_camera"``).

    Returns
    -------
    ndarray of shape (4, 4), float64
        A copy; the caller may modify it.

    Raises
    ------
    InputError
        Naming ``name`` and the problem: not real numbers, not 4x4, NaN or inf, a last row
        other than ``0 0 0 1``, a rotation part that is not orthonormal within
        :data:`POSE_TOLERANCE` (a scale or shear), or one with determinant -1 (a reflection).
    """
    try:
        arr = np.asarray(pose)
    except (TypeError, ValueError) as exc:  # ragged nested lists
        raise InputError(f"{name} must be a 4x4 matrix of real numbers ({exc})") from exc
    if arr.dtype.kind not in "iuf":
        raise InputError(f"{name} must be a 4x4 matrix of real numbers, got dtype {arr.dtype}")
    if arr.shape != (4, 4):
        raise InputError(f"{name} must be a 4x4 matrix, got shape {arr.shape}")
    p = np.array(arr, dtype=np.float64)
    if not np.isfinite(p).all():
        raise InputError(f"{name} must be finite, got NaN or inf in {p.tolist()}")
    last = p[3]
    if not (last[0] == 0.0 and last[1] == 0.0 and last[2] == 0.0 and last[3] == 1.0):
        raise InputError(f"{name} must be a rigid transform: its last row is {last.tolist()}, not 0 0 0 1")
    rot = p[:3, :3]
    off = float(np.abs(rot @ rot.T - _EYE3).max())
    if not off <= POSE_TOLERANCE:
        raise InputError(
            f"{name} must be a rigid transform: its rotation part is not orthonormal "
            f"(largest |R R^T - I| entry {off:.3g}, tolerance {POSE_TOLERANCE:g}): a scale or shear"
        )
    (a, b, c), (d, e, f), (g, h, i) = rot.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if det < 0:
        raise InputError(f"{name} must be a rigid transform: its rotation part has determinant {det:.3g}, a reflection")
    return p


def transform_points(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Apply a 4x4 transform to points: ``points @ pose[:3, :3].T + pose[:3, 3]``.

    Computed column by column, not by a BLAS matmul: OpenBLAS threads an (n, 3) x (3, 3)
    product, and on a busy machine its threads wait for cores (measured 180 ms wall for 110k
    points against 3 ms here). The pose is not checked (see :func:`validate_pose`).

    Parameters
    ----------
    points : ndarray of shape (n, 3)
    pose : ndarray of shape (4, 4)

    Returns
    -------
    ndarray of shape (n, 3), float64
    """
    t = np.asarray(pose, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    out = np.empty(p.shape)
    for j in range(3):
        out[:, j] = p[:, 0] * t[j, 0] + p[:, 1] * t[j, 1] + p[:, 2] * t[j, 2] + t[j, 3]
    return out


def invert_pose(pose: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (``R^T``, ``-R^T t``), shape (4, 4)."""
    t = np.asarray(pose, dtype=np.float64)
    inv = np.eye(4)
    inv[:3, :3] = t[:3, :3].T
    inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return inv


def _is_int(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a depth camera (pixels); the defaults are :data:`KINECT_V1`'s."""

    width: int = field(640, description="image width (px)")
    height: int = field(480, description="image height (px)")
    fx: float = field(525.0, description="focal length along x (px)")
    fy: float = field(525.0, description="focal length along y (px)")
    cx: float = field(319.5, description="principal point x (px), pixel centres at integers")
    cy: float = field(239.5, description="principal point y (px), pixel centres at integers")

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if not _is_int(value) or value <= 0:
                raise InputError(f"CameraIntrinsics.{name} must be a positive integer, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.width * self.height > MAX_PIXELS:  # the simulator allocates images of this size
            raise InputError(f"CameraIntrinsics: {self.width} x {self.height} px is more than lsn's bound of "
                             f"{MAX_PIXELS:,} pixels; refused")
        for name in ("fx", "fy", "cx", "cy"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value):
                raise InputError(f"CameraIntrinsics.{name} must be finite, got {value!r}")
            if name in ("fx", "fy") and value <= 0:
                raise InputError(f"CameraIntrinsics.{name} must be finite and > 0, got {value!r}")
            object.__setattr__(self, name, float(value))

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``: the shape of the camera's images."""
        return self.height, self.width

    def matrix(self) -> np.ndarray:
        """The 3x3 camera matrix K."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def ray_directions(self) -> np.ndarray:
        """Direction of every pixel's ray in the optical frame with z = 1, shape (height, width, 3).

        ``depth[..., None] * ray_directions()`` is the organized point cloud of a depth image.
        """
        u = (np.arange(self.width, dtype=np.float64) - self.cx) / self.fx
        v = (np.arange(self.height, dtype=np.float64) - self.cy) / self.fy
        d = np.empty((self.height, self.width, 3))
        d[..., 0] = u[None, :]
        d[..., 1] = v[:, None]
        d[..., 2] = 1.0
        return d

    def project(self, points: np.ndarray, *, min_depth: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel coordinates of camera-frame points: ``u = fx x / z + cx``, ``v = fy y / z + cy``.

        Parameters
        ----------
        points : ndarray of shape (n, 3)
            Points in the optical frame (x right, y down, z forward).
        min_depth : float
            Points with ``z <= min_depth`` (behind or at the camera, or NaN) get NaN pixels.

        Returns
        -------
        u, v : ndarray of shape (n,)
            Pixel column and row (not rounded, not limited to the image).
        z : ndarray of shape (n,)
            Depth along the optical axis.
        """
        p = np.asarray(points, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            raise InputError(f"points to project must have shape (n, 3), got {p.shape}")
        z = p[:, 2]
        front = z > min_depth
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(front, self.fx * p[:, 0] / z + self.cx, np.nan)
            v = np.where(front, self.fy * p[:, 1] / z + self.cy, np.nan)
        return u, v, z

    def scaled(self, factor: float) -> CameraIntrinsics:
        """The same camera with images resized by ``factor`` (0.25: 640x480 -> 160x120).

        Sizes are rounded to whole pixels; the focal lengths scale by ``factor``; the principal
        point keeps its place relative to the resized image's edges (pixel centres at integers).
        """
        if not _is_real(factor) or not math.isfinite(factor) or factor <= 0:
            raise InputError(f"scale factor must be finite and > 0, got {factor!r}")
        w, h = int(round(self.width * factor)), int(round(self.height * factor))
        if w < 1 or h < 1:
            raise InputError(f"scale factor {factor:g} leaves no pixel of a {self.width}x{self.height} image")
        return CameraIntrinsics(
            width=w,
            height=h,
            fx=self.fx * factor,
            fy=self.fy * factor,
            cx=(self.cx + 0.5) * w / self.width - 0.5,
            cy=(self.cy + 0.5) * h / self.height - 0.5,
        )


KINECT_V1 = CameraIntrinsics()
"""Kinect v1 depth through OpenNI, registered to the colour camera: 640x480, fx = fy = 525, centre (319.5, 239.5)."""


__all__ = ["KINECT_V1", "POSE_TOLERANCE", "CameraIntrinsics", "invert_pose", "transform_points", "validate_pose"]
