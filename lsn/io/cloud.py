"""Point-cloud files: read and write PCD, PLY and npz by suffix.

>>> cloud = read_cloud(data_path("rgbd", "pcl", "office1.pcd"), organized=True)
>>> cloud.points.shape            # (480, 640, 3), NaN where the Kinect saw nothing
>>> write_cloud("out.pcd", points, labels=person_ids)   # labels: -1 for none
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.io.fields import Cloud, cloud_from_fields
from lsn.io.pcd import read_pcd, write_pcd
from lsn.io.ply import read_ply, write_ply
from lsn.limits import MAX_POINTS
from lsn.npz import read_npz

__all__ = ["Cloud", "load_npz_cloud", "read_cloud", "save_npz_cloud", "write_cloud"]

PathLike = str | os.PathLike[str]
_SUFFIXES = (".pcd", ".ply", ".npz")


def _suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise DataFileError(f"{path}: unsupported cloud file type {suffix!r} (lsn reads {', '.join(_SUFFIXES)})")
    return suffix


def read_cloud(path: PathLike, *, organized: bool = False, keep_nan: bool = False) -> Cloud:
    """Read a point cloud from a ``.pcd``, ``.ply`` or ``.npz`` file.

    Parameters
    ----------
    path : str or PathLike
    organized : bool
        Return an organized file (e.g. a 640x480 Kinect frame) as (height, width, 3)
        points, NaN kept where nothing was seen. Unorganized files stay (n, 3).
    keep_nan : bool
        For an (n, 3) result, keep points with a non-finite coordinate (default: drop them).

    Returns
    -------
    Cloud
        ``points`` float64 (n, 3) or (h, w, 3); ``colors`` in [0, 1] and ``labels`` (-1:
        none) when the file has them; the file's ``width`` and ``height``.

    Raises
    ------
    DataFileError
        Missing, truncated or corrupt file, corrupt header, no x/y/z fields, unknown suffix.
    """
    p = Path(path)
    suffix = _suffix(p)
    if suffix == ".pcd":
        return read_pcd(p, organized=organized, keep_nan=keep_nan)
    if suffix == ".ply":
        return read_ply(p, organized=organized, keep_nan=keep_nan)
    cloud = load_npz_cloud(p)
    if cloud.organized and not organized:
        n = cloud.n_points
        columns = {"x": cloud.points[..., 0].reshape(n), "y": cloud.points[..., 1].reshape(n)}
        columns["z"] = cloud.points[..., 2].reshape(n)
        if cloud.colors is not None:
            columns.update(
                red=cloud.colors[..., 0].reshape(n),
                green=cloud.colors[..., 1].reshape(n),
                blue=cloud.colors[..., 2].reshape(n),
            )
        if cloud.labels is not None:
            columns["label"] = cloud.labels.reshape(n)
        columns.update({k: v.reshape(n, *v.shape[2:]) for k, v in cloud.fields.items()})
        return cloud_from_fields(columns, width=cloud.width, height=cloud.height, path=p, keep_nan=keep_nan)
    if not cloud.organized and not keep_nan:
        ok = cloud.valid()
        if not ok.all():
            return Cloud(
                points=cloud.points[ok],
                colors=None if cloud.colors is None else cloud.colors[ok],
                labels=None if cloud.labels is None else cloud.labels[ok],
                width=cloud.width,
                height=cloud.height,
                path=p,
                fields={k: v[ok] for k, v in cloud.fields.items()},
            )
    return cloud


def _check_cloud_arrays(
    points: np.ndarray, colors: np.ndarray | None, labels: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    pts = np.asarray(points)
    if pts.ndim not in (2, 3) or pts.shape[-1] != 3 or not np.issubdtype(pts.dtype, np.number):
        raise InputError(f"points must be a numeric array of shape (n, 3) or (h, w, 3), got {pts.dtype} {pts.shape}")
    pts = pts.astype(np.float64, copy=False)
    lead = pts.shape[:-1]
    cols = None
    if colors is not None:
        cols = np.asarray(colors, dtype=np.float64)
        if cols.shape != pts.shape:
            raise InputError(f"colors must have the shape of points {pts.shape}, got {cols.shape}")
        if not np.all(np.isfinite(cols)) or cols.min(initial=0.0) < 0.0 or cols.max(initial=0.0) > 1.0:
            raise InputError("colors must be finite and in [0, 1]")
    labs = None
    if labels is not None:
        labs = np.asarray(labels)
        if labs.shape != lead:
            raise InputError(f"labels must have shape {lead} (one per point), got {labs.shape}")
        if not np.issubdtype(labs.dtype, np.integer):
            raise InputError(f"labels must be integers (-1 for none), got dtype {labs.dtype}")
        if labs.size and (labs.min() < np.iinfo(np.int32).min or labs.max() > np.iinfo(np.int32).max):
            raise InputError("labels must fit in int32")
    return pts, cols, labs


def _refuse_existing(path: Path, overwrite: bool) -> None:
    if path.exists() and not overwrite:
        raise DataFileError(f"{path}: exists; pass overwrite=True to replace it")


def _atomic_target(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    return Path(tmp)


def write_cloud(
    path: PathLike,
    points: np.ndarray,
    colors: np.ndarray | None = None,
    labels: np.ndarray | None = None,
    *,
    binary: bool = True,
    overwrite: bool = False,
) -> Path:
    """Write a cloud with optional colours and per-point labels to ``.pcd``, ``.ply`` or ``.npz``.

    Parameters
    ----------
    points : ndarray of shape (n, 3) or (h, w, 3)
        An (h, w, 3) array is written organized (NaN kept); coordinates are stored as
        float32 in PCD/PLY, float64 in npz.
    colors : ndarray of points' shape, values in [0, 1], optional
        Stored as 8 bits per channel in PCD/PLY.
    labels : int ndarray of shape points.shape[:-1], optional
        Per-point label, -1 for none (stored as int32).
    binary : bool
        Binary (default) or ascii PCD/PLY.
    overwrite : bool
        Replace an existing file; otherwise an existing file raises DataFileError.

    Returns
    -------
    Path
        ``path``. The file is written to a temporary name beside it and renamed, so a
        failed write never leaves a half file under ``path``.
    """
    p = Path(path)
    suffix = _suffix(p)
    pts, cols, labs = _check_cloud_arrays(points, colors, labels)
    _refuse_existing(p, overwrite)
    tmp = _atomic_target(p)
    try:
        if suffix == ".pcd":
            write_pcd(tmp, pts, cols, labs, binary=binary)
        elif suffix == ".ply":
            write_ply(tmp, pts, cols, labs, binary=binary)
        else:
            arrays = {"points": pts}
            if cols is not None:
                arrays["colors"] = cols
            if labs is not None:
                arrays["labels"] = labs.astype(np.int64)
            with tmp.open("wb") as fh:
                np.savez(fh, **arrays)
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)
    return p


def save_npz_cloud(path: PathLike, *, overwrite: bool = False, **arrays: np.ndarray) -> Path:
    """Save a cloud and any per-point arrays to ``.npz`` (no pickled objects).

    Parameters
    ----------
    path : str or PathLike
        Must end in ``.npz``.
    overwrite : bool
        Replace an existing file.
    **arrays : ndarray
        ``points`` ((n, 3) or (h, w, 3)) is required; ``colors`` and ``labels`` follow
        :func:`write_cloud`'s rules; every other array must have one entry per point
        (leading shape ``points.shape[:-1]``) and a numeric or bool dtype.
    """
    p = Path(path)
    if p.suffix.lower() != ".npz":
        raise InputError(f"{p}: an npz cloud file must end in .npz")
    if "points" not in arrays:
        raise InputError(f"save_npz_cloud needs points=...; got {sorted(arrays)}")
    pts, cols, labs = _check_cloud_arrays(arrays["points"], arrays.get("colors"), arrays.get("labels"))
    out: dict[str, np.ndarray] = {"points": pts}
    if cols is not None:
        out["colors"] = cols
    if labs is not None:
        out["labels"] = labs.astype(np.int64)
    lead = pts.shape[:-1]
    for name, value in arrays.items():
        if name in out or name in ("colors", "labels"):
            continue
        arr = np.asarray(value)
        if arr.dtype.kind not in "biuf":
            raise InputError(f"array {name!r} has dtype {arr.dtype}; only numeric or bool arrays are saved")
        if arr.shape[: len(lead)] != lead:
            raise InputError(f"array {name!r} has shape {arr.shape}; it needs one entry per point {lead}")
        out[name] = arr
    _refuse_existing(p, overwrite)
    tmp = _atomic_target(p)
    try:
        with tmp.open("wb") as fh:
            np.savez(fh, **out)
        os.replace(tmp, p)
    finally:
        tmp.unlink(missing_ok=True)
    return p


def load_npz_cloud(path: PathLike) -> Cloud:
    """Load a cloud saved by :func:`save_npz_cloud` or :func:`write_cloud` (arrays as stored).

    ``points`` keeps its stored shape ((n, 3) or (h, w, 3)); arrays other than
    ``points``, ``colors`` and ``labels`` go to :attr:`Cloud.fields`.

    Raises
    ------
    DataFileError
        Missing, truncated or corrupt file, pickled objects, no or malformed ``points``.
    """
    p = Path(path)
    arrays = read_npz(p, what="npz file")
    if "points" not in arrays:
        raise DataFileError(f"{p}: npz cloud without a 'points' array (has {sorted(arrays)})")
    if arrays["points"].size // 3 > MAX_POINTS:
        raise DataFileError(f"{p}: {arrays['points'].size // 3:,} points, more than lsn reads ({MAX_POINTS:,}); refused")
    try:
        pts, cols, labs = _check_cloud_arrays(
            arrays.pop("points"), arrays.pop("colors", None), arrays.pop("labels", None)
        )
    except InputError as err:
        raise DataFileError(f"{p}: {err}") from err
    lead = pts.shape[:-1]
    for name, arr in arrays.items():
        if arr.shape[: len(lead)] != lead:
            raise DataFileError(f"{p}: array {name!r} of shape {arr.shape} does not have one entry per point {lead}")
    height, width = (lead[0], lead[1]) if len(lead) == 2 else (1, lead[0])
    return Cloud(
        points=pts,
        colors=cols,
        labels=None if labs is None else labs.astype(np.int64),
        width=int(width),
        height=int(height),
        path=p,
        fields=arrays,
    )
