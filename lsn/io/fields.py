"""The :class:`Cloud` every cloud reader returns, and the conversion of per-point fields into it.

PCD, PLY and ``sensor_msgs/PointCloud2`` all store a cloud as named per-point fields
(``x y z rgb label intensity ...``). :func:`cloud_from_fields` turns such columns into a
:class:`Cloud` in one place, so that every reader treats colours, labels, NaN and
organization the same way.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError

__all__ = ["Cloud", "cloud_from_fields", "pack_rgb", "unpack_rgb"]

# Field names that carry a colour packed into one 32-bit word (PCL's convention: 0xAARRGGBB).
_PACKED_COLOR = ("rgb", "rgba")
# Field names of separate colour channels (PLY's convention).
_CHANNELS = (("red", "green", "blue"), ("r", "g", "b"))
_LABEL = ("label",)


@dataclass(frozen=True, eq=False)
class Cloud:
    """A point cloud read from a file or a bag message (compared by identity: it holds arrays).

    Attributes
    ----------
    points : ndarray of shape (n, 3), or (height, width, 3) when read with ``organized=True``
        x, y, z in the file's frame (metres), float64. Unorganized clouds hold only
        finite points unless read with ``keep_nan=True``; organized ones keep NaN where
        the sensor saw nothing.
    colors : ndarray of shape points.shape, float64 in [0, 1], or None
        r, g, b per point.
    labels : ndarray of shape points.shape[:-1], int64, or None
        A per-point label (e.g. person id); -1 means none.
    width, height : int
        The layout stored in the file (``height == 1`` for an unorganized cloud); they
        describe the file even when ``points`` was flattened.
    path : Path or None
        The file read.
    fields : mapping of str to ndarray of shape points.shape[:-1] (or + (count,))
        Every other per-point field of the file (``intensity``, ``normal_x`` ...).
    """

    points: np.ndarray
    colors: np.ndarray | None = None
    labels: np.ndarray | None = None
    width: int = 0
    height: int = 1
    path: Path | None = None
    fields: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def organized(self) -> bool:
        """True when ``points`` has the image layout (height, width, 3)."""
        return self.points.ndim == 3

    @property
    def n_points(self) -> int:
        """Number of points held (including NaN points of an organized cloud)."""
        return int(np.prod(self.points.shape[:-1]))

    def valid(self) -> np.ndarray:
        """Boolean mask of points with finite x, y and z, shape ``points.shape[:-1]``."""
        return np.isfinite(self.points).all(axis=-1)


def unpack_rgb(values: np.ndarray) -> np.ndarray:
    """Colours packed into 32-bit words (PCL ``rgb``/``rgba``) -> (n, 3) float64 in [0, 1].

    Parameters
    ----------
    values : ndarray of shape (n,)
        float32 (the bits reinterpreted, PCL's ``rgb F 4``) or an integer type.
    """
    values = np.ascontiguousarray(values)
    values = values.astype(values.dtype.newbyteorder("="), copy=False)  # big-endian PointCloud2
    if values.dtype == np.float32:
        bits = values.view(np.uint32)
    elif values.dtype == np.float64:
        # ASCII PCD files print the packed float; its float32 bits are the colour.
        bits = values.astype(np.float32).view(np.uint32)
    else:
        bits = values.astype(np.uint32)
    rgb = np.stack([(bits >> 16) & 0xFF, (bits >> 8) & 0xFF, bits & 0xFF], axis=-1)
    return rgb.astype(np.float64) / 255.0


def pack_rgb(colors: np.ndarray) -> np.ndarray:
    """(n, 3) colours in [0, 1] -> (n,) uint32 words 0x00RRGGBB (the inverse of :func:`unpack_rgb`)."""
    c = np.clip(np.rint(np.asarray(colors, dtype=np.float64) * 255.0), 0, 255).astype(np.uint32)
    return (c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]


def _native(a: np.ndarray) -> np.ndarray:
    return a if a.dtype.isnative else a.astype(a.dtype.newbyteorder("="))


def cloud_from_fields(
    columns: Mapping[str, np.ndarray],
    *,
    width: int,
    height: int,
    path: Path | None,
    organized: bool = False,
    keep_nan: bool = False,
) -> Cloud:
    """Build a :class:`Cloud` from per-point field columns.

    Parameters
    ----------
    columns : mapping of field name to ndarray of shape (n,) or (n, count)
        The fields of the file in file order; must include ``x``, ``y`` and ``z``.
        Colours come from ``rgb``/``rgba`` (packed) or ``red green blue``; labels from
        ``label``; every other field goes to :attr:`Cloud.fields`.
    width, height : int
        The file's layout; ``width * height`` must equal n.
    path : Path or None
        The file, for error messages and :attr:`Cloud.path`.
    organized : bool
        Return (height, width, 3) arrays when the file is organized (``height > 1``);
        NaN points are then always kept.
    keep_nan : bool
        For an unorganized result, keep points whose x, y or z is not finite.

    Raises
    ------
    DataFileError
        When x, y or z is missing or the layout does not match the number of points.
    """
    name = str(path) if path is not None else "<cloud>"
    columns = {k: _native(np.asarray(v)) for k, v in columns.items()}
    missing = [axis for axis in ("x", "y", "z") if axis not in columns]
    if missing:
        raise DataFileError(
            f"{name}: point fields are {list(columns)}; a cloud needs x, y and z (missing {' '.join(missing)})"
        )
    n = int(np.asarray(columns["x"]).shape[0])
    for key, col in columns.items():
        if np.asarray(col).shape[:1] != (n,):
            raise DataFileError(f"{name}: field {key!r} has {np.asarray(col).shape[0]} values, x has {n}")
    if width * height != n:
        raise DataFileError(f"{name}: width {width} x height {height} != {n} points")
    points = np.column_stack([np.asarray(columns[a], dtype=np.float64).reshape(n) for a in ("x", "y", "z")])

    colors = None
    used = {"x", "y", "z"}
    for key in _PACKED_COLOR:
        if key in columns:
            colors = unpack_rgb(np.asarray(columns[key]).reshape(n))
            used.add(key)
            break
    if colors is None:
        for names in _CHANNELS:
            if all(k in columns for k in names):
                chans = [np.asarray(columns[k]) for k in names]
                scale = 255.0 if np.issubdtype(chans[0].dtype, np.integer) else 1.0
                colors = np.column_stack([c.reshape(n).astype(np.float64) / scale for c in chans])
                used.update(names)
                break
    labels = None
    for key in _LABEL:
        if key in columns:
            labels = np.asarray(columns[key]).reshape(n).astype(np.int64)
            used.add(key)
    extra = {k: np.asarray(v) for k, v in columns.items() if k not in used and k != "_"}

    if organized and height > 1:
        shape2 = (height, width)
        points = points.reshape(*shape2, 3)
        colors = None if colors is None else colors.reshape(*shape2, 3)
        labels = None if labels is None else labels.reshape(shape2)
        extra = {k: v.reshape(*shape2, *v.shape[1:]) for k, v in extra.items()}
    elif not keep_nan:
        ok = np.isfinite(points).all(axis=1)
        if not ok.all():
            points = points[ok]
            colors = None if colors is None else colors[ok]
            labels = None if labels is None else labels[ok]
            extra = {k: v[ok] for k, v in extra.items()}
    return Cloud(
        points=points, colors=colors, labels=labels, width=int(width), height=int(height), path=path, fields=extra
    )
