"""Bounds on what an input file may make lsn allocate, checked before anything is allocated.

Every reader (clouds, bags, images, npz archives, model files, JSON and TOML) checks the sizes a
file *claims* (header counts, zip member sizes, compressed-stream sizes, image dimensions, JSON
nesting) against these bounds and against the file's own length before it allocates, so that a
small hostile file cannot make lsn allocate gigabytes:

* :data:`MAX_BYTES` -- no buffer a file makes lsn allocate exceeds 1 GiB;
* :func:`unpack_bound` -- a compressed payload (deflate in zip and npz, LZF in PCD) may unpack to at
  most :data:`MAX_RATIO` times its compressed size (64 MiB always allowed), and never above
  :data:`MAX_BYTES`: an input under 10 MB never unpacks to more than 1 GB;
* :data:`MAX_POINTS` -- points of one cloud (a Kinect frame has 307,200);
* :data:`MAX_PIXELS` -- pixels of one image (a depth image is 640 x 480);
* :data:`MAX_JSON_BYTES`, :data:`MAX_JSON_DEPTH` -- a metadata, manifest or pose JSON.

:func:`parse_json` and :func:`read_text` are the bounded readers of small text files.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from lsn.errors import DataFileError, LsnError

MAX_BYTES = 1 << 30
"""Largest buffer (bytes) that the contents of one file may make lsn allocate: 1 GiB."""

MAX_RATIO = 100
"""Largest ratio of unpacked to packed size accepted for a compressed payload."""

MIN_UNPACK = 64 << 20
"""Unpacked size (bytes) always accepted, whatever the ratio: 64 MiB."""

MAX_POINTS = 20_000_000
"""Most points in one cloud (a 640 x 480 Kinect frame has 307,200)."""

MAX_PIXELS = 40_000_000
"""Most pixels in one image (a depth image has 307,200; a flattened voxel crop about 1,000)."""

MAX_JSON_BYTES = 16 << 20
"""Largest JSON document read (model metadata, a manifest, a pose): 16 MiB."""

MAX_JSON_DEPTH = 64
"""Deepest nesting of lists and objects accepted in a JSON document."""

__all__ = [
    "MAX_BYTES", "MAX_JSON_BYTES", "MAX_JSON_DEPTH", "MAX_PIXELS", "MAX_POINTS", "MAX_RATIO", "MIN_UNPACK",
    "check_bytes", "json_depth", "parse_json", "read_text", "unpack_bound",
]


def unpack_bound(packed: int, max_bytes: int = MAX_BYTES) -> int:
    """The most bytes ``packed`` compressed bytes may unpack to: ``min(max_bytes, max(64 MiB, 100 x packed))``."""
    return min(int(max_bytes), max(MIN_UNPACK, MAX_RATIO * int(packed)))


def check_bytes(nbytes: int, where: Any, what: str, *, limit: int = MAX_BYTES, error: type[LsnError] = DataFileError) -> None:
    """Raise ``error`` naming ``where`` unless ``nbytes`` (what ``what`` would allocate) is within ``limit``."""
    if nbytes > limit:
        raise error(f"{where}: {what} would take {nbytes:,} bytes, more than lsn's bound of {limit:,}; refused")


def json_depth(value: Any) -> int:
    """Nesting depth of lists and dicts in a decoded JSON value (a scalar: 0), without recursion."""
    depth, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            items = v.values()
        elif isinstance(v, list):
            items = v
        else:
            continue
        depth = max(depth, d)
        stack.extend((x, d + 1) for x in items if isinstance(x, (dict, list)))
    return depth


def parse_json(
    data: bytes | str, where: Any, *, what: str = "JSON", max_bytes: int = MAX_JSON_BYTES,
    max_depth: int = MAX_JSON_DEPTH, error: type[LsnError] = DataFileError,
) -> Any:
    """Decode a JSON document of at most ``max_bytes`` and ``max_depth`` levels; else ``error`` naming ``where``.

    Raises
    ------
    error
        Too large, not UTF-8, not valid JSON, or nested deeper than ``max_depth`` (also when so
        deep that Python's decoder runs out of stack).
    """
    size = len(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
    if size > max_bytes:
        raise error(f"{where}: {what} of {size:,} bytes, more than lsn's bound of {max_bytes:,}; refused")
    try:
        text = data.decode("utf-8") if isinstance(data, bytes) else data
        value = json.loads(text)
    except RecursionError:
        raise error(f"{where}: {what} is nested too deeply (more than {max_depth} levels); refused") from None
    except (UnicodeDecodeError, ValueError) as exc:
        raise error(f"{where}: {what} is not valid JSON ({exc})") from exc
    if json_depth(value) > max_depth:
        raise error(f"{where}: {what} is nested too deeply (more than {max_depth} levels); refused")
    return value


def read_text(path: str | os.PathLike[str], *, what: str = "file", max_bytes: int = MAX_JSON_BYTES,
              error: type[LsnError] = DataFileError) -> str:
    """The UTF-8 text of a small file, refused (``error`` naming it) when missing, a folder, larger than ``max_bytes`` or not text."""
    p = Path(path)
    try:
        if p.is_dir():
            raise error(f"{p}: a folder, not a {what}")
        size = p.stat().st_size
        if size > max_bytes:
            raise error(f"{p}: a {what} of {size:,} bytes, more than lsn's bound of {max_bytes:,}; refused")
        with p.open("rb") as fh:
            raw = fh.read(max_bytes + 1)
    except FileNotFoundError:
        raise error(f"{p}: no such {what}") from None
    except LsnError:
        raise
    except OSError as exc:
        raise error(f"{p}: cannot read the {what} ({exc.strerror or exc})") from exc
    if len(raw) > max_bytes:
        raise error(f"{p}: a {what} of more than {max_bytes:,} bytes, lsn's bound; refused")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{p}: not a {what} of UTF-8 text ({exc})") from exc
