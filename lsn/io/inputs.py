"""What users already hold, converted at the detectors' boundary: one function per kind of input.

* :func:`as_points` -- a point cloud: a numpy array, an ``open3d.geometry.PointCloud``, an
  ``open3d.t.geometry.PointCloud`` or a ``sensor_msgs/msg/PointCloud2`` message read by
  rosbags; the RGB-D detector's cloud and each sensor cloud of the voxel detector.
* :func:`as_scan` -- a 2D laser scan: a :class:`~lsn.scan.LaserScan`, a
  ``sensor_msgs/msg/LaserScan`` message read by rosbags, or a ``(ranges, angle_min,
  angle_increment)`` tuple; the laser detector's scans.

Open3D objects are recognised with ``isinstance`` on Open3D's own classes. A rosbags message
is recognised by its class's ``__msgtype__`` name: rosbags makes a new message class for every
typestore and for every bag whose stored definitions it reads (``AnyReader``), so no class
to test ``isinstance`` against exists; the name is the type rosbags gives the message.
Anything else raises :class:`~lsn.errors.InputError` naming the type given and the types accepted.
The messages are decoded by the readers of :mod:`lsn.io.bag`.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.io.bag import LASER_SCAN, POINT_CLOUD2, _cloud_from_pc2, _scan_from_msg
from lsn.scan import LaserScan

__all__ = ["CLOUD_TYPES", "SCAN_TYPES", "as_points", "as_scan"]

#: What :func:`as_points` accepts, as its error message names it.
CLOUD_TYPES = (
    "numpy.ndarray of shape (n, 3) or (h, w, 3)",
    "open3d.geometry.PointCloud",
    "open3d.t.geometry.PointCloud",
    f"a rosbags {POINT_CLOUD2} message",
)
#: What :func:`as_scan` accepts, as its error message names it.
SCAN_TYPES = (
    "lsn.scan.LaserScan",
    f"a rosbags {LASER_SCAN} message",
    "a tuple (ranges, angle_min, angle_increment)",
)


def _type_name(obj: Any) -> str:
    t = type(obj)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def _msgtype(obj: Any) -> str | None:
    """The rosbags message type name (``pkg/msg/Type``) of ``obj``'s class, None for other objects."""
    name = vars(type(obj)).get("__msgtype__")
    return name if isinstance(name, str) else None


def _refuse(what: str, obj: Any, accepted: tuple[str, ...]) -> InputError:
    kind = _msgtype(obj)
    given = f"a {kind} message" if kind else _type_name(obj)
    return InputError(f"{what}: got {given}; accepted: {', '.join(accepted)}")


def as_points(cloud: Any, what: str = "cloud") -> np.ndarray:
    """The points of a cloud as a numpy array, sensor frame, metres.

    Parameters
    ----------
    cloud : ndarray of shape (n, 3) or (h, w, 3), open3d.geometry.PointCloud, open3d.t.geometry.PointCloud \
or sensor_msgs/msg/PointCloud2 message
        A numpy array is returned as it is (the caller checks its shape and dtype). An Open3D cloud
        gives its positions, (n, 3). A PointCloud2 message gives (height, width, 3) when organised
        (height > 1), else (width, 3), NaN points kept.
    what : str
        The argument's name in error messages.

    Returns
    -------
    ndarray of shape (n, 3) or (h, w, 3)

    Raises
    ------
    InputError
        Any other type (the message names it and the accepted ones), or a PointCloud2 message
        without x, y, z or whose fields do not fit its data.
    """
    if isinstance(cloud, np.ndarray):
        return cloud
    if _msgtype(cloud) == POINT_CLOUD2:
        try:
            return _cloud_from_pc2(cloud, Path(f"{what} ({POINT_CLOUD2} message)"), True, True).points
        except DataFileError as exc:  # the reader's error, but the message is in memory
            raise InputError(str(exc)) from exc
    # an object can be an Open3D cloud only when Open3D is imported: do not import it (0.4 s) to refuse a list
    o3d = sys.modules.get("open3d")
    if o3d is not None:
        if isinstance(cloud, o3d.geometry.PointCloud):
            return np.asarray(cloud.points, dtype=np.float64)
        if isinstance(cloud, o3d.t.geometry.PointCloud):
            if "positions" not in cloud.point:  # an empty tensor cloud has no positions at all
                return np.zeros((0, 3))
            return cloud.point.positions.cpu().numpy()
    raise _refuse(what, cloud, CLOUD_TYPES)


def as_scan(scan: Any) -> LaserScan:
    """A laser scan as a :class:`~lsn.scan.LaserScan`.

    Parameters
    ----------
    scan : LaserScan, sensor_msgs/msg/LaserScan message or tuple (ranges, angle_min, angle_increment)
        A message keeps its header's stamp and frame id and its range limits; a tuple gives a
        scan without range limits (non-finite or zero ranges are no returns), stamp 0, frame "laser".

    Raises
    ------
    InputError
        Any other type (the message names it and the accepted ones), or fields a scan cannot have.
    """
    if isinstance(scan, LaserScan):
        return scan
    if _msgtype(scan) == LASER_SCAN:
        try:
            return _scan_from_msg(scan, 0, Path(f"scan ({LASER_SCAN} message)"), "header")
        except DataFileError as exc:  # the reader's error, but the message is in memory
            raise InputError(str(exc)) from exc
    if isinstance(scan, tuple):
        if len(scan) != 3:
            raise InputError(f"scan: a tuple must be (ranges, angle_min, angle_increment), got {len(scan)} items")
        ranges, angle_min, angle_increment = scan
        try:
            angles = float(angle_min), float(angle_increment)
        except (TypeError, ValueError) as exc:
            raise InputError(f"scan: angle_min and angle_increment must be numbers ({exc})") from exc
        return LaserScan(np.asarray(ranges), *angles)  # LaserScan checks the ranges
    raise _refuse("scan", scan, SCAN_TYPES)
