"""The one reader of ``.npz`` archives: numeric arrays only, never unpickles, bounded in size.

Every ``.npz`` lsn reads (model files, npz clouds, depth sequences) goes through
:func:`read_npz`. It opens the archive itself, checks every member before reading it (an
``.npy`` array, not of dtype object, whose header's shape fits the member's size) and the
archive's total uncompressed size (the zip headers' ``file_size``) against a bound and against
the archive's own size (:func:`lsn.limits.unpack_bound`: at most 100 times the file, 1 GiB in all),
then reads the arrays with ``allow_pickle=False``. Whatever is wrong with the file comes back as
one :class:`~lsn.errors.DataFileError` naming it.
"""

from __future__ import annotations

import math
import os
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError
from lsn.limits import MAX_BYTES, unpack_bound

MAX_NPZ_BYTES = MAX_BYTES
"""Default bound on the total uncompressed size of an archive's members (1 GiB, :data:`lsn.limits.MAX_BYTES`)."""

MAX_MEMBERS = 10_000
"""Most members an archive may have."""

__all__ = ["MAX_NPZ_BYTES", "read_npz"]


def read_npz(
    path: str | os.PathLike[str],
    *,
    what: str = "file",
    max_bytes: int = MAX_NPZ_BYTES,
    member_bytes: Mapping[str, int] | None = None,
) -> dict[str, np.ndarray]:
    """Read every array of an ``.npz`` archive.

    Parameters
    ----------
    path : str or PathLike
    what : str
        What the file should be, for the messages (``"npz file"``, ``"lsn model file"``).
    max_bytes : int
        Largest total uncompressed size of the members, from the zip headers, checked before
        anything is decompressed; the total must also be within :func:`lsn.limits.unpack_bound`
        of the file's size (100 times it, 64 MiB always allowed).
    member_bytes : mapping of str to int, optional
        Smaller bounds for single arrays by name (e.g. a model file's metadata).

    Returns
    -------
    dict of str to ndarray
        The arrays by name (the member name without ``.npy``), in archive order.

    Raises
    ------
    DataFileError
        Naming the file: missing, not a zip archive, truncated or corrupt (also a CRC error),
        a member that is not an ``.npy`` array, an array of dtype object (pickled objects),
        an array header that claims more data than its member holds, members larger in
        total than ``max_bytes`` or than the file's size allows, a member above its
        ``member_bytes`` bound, or more than :data:`MAX_MEMBERS` members.
    """
    p = Path(path)
    if p.is_dir():
        raise DataFileError(f"{p}: a folder, not a {what}")
    if not p.is_file():
        raise DataFileError(f"{p}: no such {what}")
    try:
        bound = unpack_bound(p.stat().st_size, max_bytes)
        with zipfile.ZipFile(p) as zf:
            infos = zf.infolist()
            if len(infos) > MAX_MEMBERS:
                raise DataFileError(f"{p}: {what} with {len(infos):,} members, more than {MAX_MEMBERS:,}; refused")
            total = sum(info.file_size for info in infos)
            if total > bound:
                big = sorted(infos, key=lambda i: -i.file_size)[:3]
                raise DataFileError(
                    f"{p}: {what} would unpack to {total:,} bytes, more than the bound of {bound:,} "
                    f"(largest members: {', '.join(f'{i.filename} {i.file_size:,}' for i in big)}); refused"
                )
            out = {}
            for info in infos:
                key = _check_member(p, zf, info)
                limit = (member_bytes or {}).get(key)
                if limit is not None and info.file_size > limit:
                    raise DataFileError(
                        f"{p}: array {key!r} of {info.file_size:,} bytes, more than its bound of {limit:,}; refused"
                    )
                if key in out:
                    raise DataFileError(f"{p}: array {key!r} stored twice; corrupt")
                with zf.open(info) as fh:
                    out[key] = np.lib.format.read_array(fh, allow_pickle=False)
            return out
    except DataFileError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, OSError, ValueError, EOFError, KeyError,
            NotImplementedError, RuntimeError, OverflowError) as err:  # what zipfile and numpy raise on a broken file
        raise DataFileError(f"{p}: not a readable {what}, truncated or corrupt? ({type(err).__name__}: {err})") from err


def _check_member(path: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> str:
    """The array name of member ``info`` after checking its ``.npy`` header (shape, dtype) against its size."""
    name = info.filename
    if not name.endswith(".npy"):
        raise DataFileError(f"{path}: member {name!r} is not an array (.npy); not an npz of arrays")
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)
        read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
        shape, _, dtype = read_header(fh)
    key = name[: -len(".npy")]
    if dtype.hasobject:
        raise DataFileError(f"{path}: npz holds pickled objects (array {key!r} of dtype {dtype}); refused")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > info.file_size:
        raise DataFileError(
            f"{path}: array {key!r} claims {nbytes:,} bytes (shape {shape}, {dtype}) but its member holds "
            f"{info.file_size:,}; corrupt"
        )
    return key
