"""PCD files (Point Cloud Library, v0.7 and v0.6): ascii, binary and binary_compressed.

The header is parsed here, and so are the ascii and binary payloads (numpy). A
binary_compressed payload is LZF-compressed; Open3D's tensor reader decompresses it
(about 10x faster than the pure-Python LZF decoder here) whenever it returns exactly
the fields the header declares, with their dtypes; otherwise (padding fields, counts
above 1, a corrupt stream) the Python decoder does. Both give the same numbers: the
tests compare them on the shared clouds and on files with labels and extra fields.
"""

from __future__ import annotations

import io
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.io.fields import Cloud, cloud_from_fields, pack_rgb
from lsn.limits import MAX_BYTES, MAX_POINTS, unpack_bound

__all__ = ["PcdHeader", "read_pcd", "read_pcd_header", "write_pcd"]

log = logging.getLogger(__name__)

_TYPES = {
    ("F", 4): "f4",
    ("F", 8): "f8",
    ("I", 1): "i1",
    ("I", 2): "i2",
    ("I", 4): "i4",
    ("I", 8): "i8",
    ("U", 1): "u1",
    ("U", 2): "u2",
    ("U", 4): "u4",
    ("U", 8): "u8",
}
_DATA_KINDS = ("ascii", "binary", "binary_compressed")
_KEYS = ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA")
_MAX_HEADER = 1 << 16
_MAX_RECORD = 1 << 16  # bytes of one point (PCL's largest descriptors, VFH, take 1,232)


@dataclass(frozen=True)
class PcdHeader:
    """The header of a PCD file.

    Attributes
    ----------
    fields : tuple of str
        Field names in file order (``_`` marks padding).
    sizes, counts : tuple of int
        Bytes per element and elements per field.
    types : tuple of str
        ``F`` (float), ``I`` (signed) or ``U`` (unsigned) per field.
    width, height, points : int
        Layout and number of points (``height > 1``: organized).
    data : str
        ``ascii``, ``binary`` or ``binary_compressed``.
    data_offset : int
        Byte offset of the payload in the file.
    """

    fields: tuple[str, ...]
    sizes: tuple[int, ...]
    types: tuple[str, ...]
    counts: tuple[int, ...]
    width: int
    height: int
    points: int
    data: str
    data_offset: int

    def dtype(self) -> np.dtype:
        """The packed little-endian record of one point (binary layout)."""
        names, formats = [], []
        for k, (name, size, typ, count) in enumerate(
            zip(self.fields, self.sizes, self.types, self.counts, strict=True)
        ):
            base = np.dtype("<" + _TYPES[(typ, size)])
            names.append(name if name != "_" and name not in names else f"__pad{k}")
            formats.append(base if count == 1 else (base, (count,)))
        return np.dtype({"names": names, "formats": formats})


def _ints(values: list[str], key: str, path: Path) -> tuple[int, ...]:
    try:
        out = tuple(int(v) for v in values)
    except ValueError:
        raise DataFileError(
            f"{path}: corrupt PCD header: {key} {' '.join(values)!r} is not a list of integers"
        ) from None
    if any(v < 0 for v in out):
        raise DataFileError(f"{path}: corrupt PCD header: {key} has a negative value")
    return out


def _parse_header(raw: bytes, path: Path) -> PcdHeader:
    entries: dict[str, list[str]] = {}
    pos = 0
    while True:
        end = raw.find(b"\n", pos)
        if end < 0 and raw[pos:].lstrip().upper().startswith(b"DATA"):
            end = len(raw)  # a DATA line without newline ends the file: an empty cloud
        if end < 0 or end > _MAX_HEADER:
            if not entries:
                raise DataFileError(f"{path}: not a PCD file (no header lines)")
            raise DataFileError(f"{path}: corrupt or truncated PCD header (no DATA line)")
        try:
            line = raw[pos:end].decode("ascii").strip()
        except UnicodeDecodeError:
            raise DataFileError(f"{path}: not a PCD file (binary bytes in the header at byte {pos})") from None
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        key = key.upper()
        if key not in _KEYS and not entries:
            raise DataFileError(f"{path}: not a PCD file (its first line is {line[:40]!r})")
        if key not in _KEYS:
            raise DataFileError(f"{path}: corrupt PCD header: unknown line {line[:60]!r}")
        entries[key] = values
        if key == "DATA":
            break
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT"):
        if key not in entries:
            raise DataFileError(f"{path}: corrupt PCD header: no {key} line")
    fields = tuple(entries["FIELDS"])
    sizes = _ints(entries["SIZE"], "SIZE", path)
    types = tuple(t.upper() for t in entries["TYPE"])
    counts = _ints(entries.get("COUNT", ["1"] * len(fields)), "COUNT", path)
    if not fields or not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise DataFileError(
            f"{path}: corrupt PCD header: {len(fields)} FIELDS but {len(sizes)} SIZE, {len(types)} TYPE, "
            f"{len(counts)} COUNT entries"
        )
    for name, size, typ in zip(fields, sizes, types, strict=True):
        if (typ, size) not in _TYPES:
            raise DataFileError(f"{path}: corrupt PCD header: field {name!r} has TYPE {typ} SIZE {size}")
    if any(c < 1 for c in counts):
        raise DataFileError(f"{path}: corrupt PCD header: COUNT {' '.join(map(str, counts))} (each must be >= 1)")
    record = sum(s * c for s, c in zip(sizes, counts, strict=True))
    if record > _MAX_RECORD:
        raise DataFileError(f"{path}: corrupt PCD header: {record:,} bytes per point (SIZE x COUNT), more than {_MAX_RECORD:,}")
    named = [f for f in fields if f != "_"]
    if len(set(named)) != len(named):
        twice = sorted({f for f in named if named.count(f) > 1})
        raise DataFileError(f"{path}: corrupt PCD header: field(s) {', '.join(twice)} declared twice")
    (width,) = _ints(entries["WIDTH"][:1] or ["x"], "WIDTH", path)
    (height,) = _ints(entries["HEIGHT"][:1] or ["x"], "HEIGHT", path)
    (points,) = _ints(entries.get("POINTS", [str(width * height)])[:1] or ["x"], "POINTS", path)
    if points != width * height:
        raise DataFileError(f"{path}: corrupt PCD header: POINTS {points} != WIDTH {width} x HEIGHT {height}")
    if points > MAX_POINTS:
        raise DataFileError(f"{path}: PCD header claims {points:,} points, more than lsn reads ({MAX_POINTS:,}); refused")
    data = (entries["DATA"] or [""])[0].lower()
    if data not in _DATA_KINDS:
        raise DataFileError(f"{path}: corrupt PCD header: DATA {data!r} is not one of {', '.join(_DATA_KINDS)}")
    return PcdHeader(fields, sizes, types, counts, width, height, points, data, pos)


def read_pcd_header(path: str | os.PathLike[str]) -> PcdHeader:
    """Parse only the header of a PCD file."""
    p = Path(path)
    with _open(p) as fh:
        return _parse_header(fh.read(_MAX_HEADER + 1), p)


def _open(p: Path) -> io.BufferedReader:
    try:
        return p.open("rb")
    except FileNotFoundError:
        raise DataFileError(f"{p}: no such file") from None
    except OSError as err:
        raise DataFileError(f"{p}: cannot read ({err})") from err


def lzf_decompress(data: bytes | memoryview, out_size: int) -> bytes:
    """Decompress an LZF block (liblzf's format, as PCL writes it) of known decompressed size.

    Raises
    ------
    InputError (a ValueError)
        When the stream is corrupt or does not decompress to ``out_size`` bytes, or ``out_size`` is
        negative or above :data:`lsn.limits.MAX_BYTES` (checked before anything is allocated).
    """
    out_size = int(out_size)
    if not 0 <= out_size <= MAX_BYTES:
        raise InputError(f"LZF: decompressed size {out_size:,} outside [0, {MAX_BYTES:,}] (lsn's bound); refused")
    try:
        return _lzf_decompress(bytes(data), out_size)
    except ValueError as err:
        raise InputError(f"LZF: {err}") from None


def _lzf_decompress(src: bytes, out_size: int) -> bytes:
    out = bytearray(out_size)
    i = o = 0
    n = len(src)
    try:
        while i < n:
            ctrl = src[i]
            i += 1
            if ctrl < 32:  # literal run of ctrl + 1 bytes
                ln = ctrl + 1
                if i + ln > n or o + ln > out_size:
                    raise ValueError(f"literal run past the end at input byte {i}")
                out[o : o + ln] = src[i : i + ln]
                i += ln
                o += ln
            else:  # back reference
                ln = ctrl >> 5
                if ln == 7:
                    ln += src[i]
                    i += 1
                ln += 2
                ref = o - ((ctrl & 0x1F) << 8) - src[i] - 1
                i += 1
                if ref < 0 or o + ln > out_size:
                    raise ValueError(f"back reference out of range at input byte {i}")
                if ref + ln <= o:
                    out[o : o + ln] = out[ref : ref + ln]
                else:  # overlapping: the pattern repeats
                    dist = o - ref
                    pattern = bytes(out[ref:o])
                    out[o : o + ln] = (pattern * (ln // dist + 1))[:ln]
                o += ln
    except IndexError:
        raise ValueError("stream ends inside a back reference") from None
    if o != out_size:
        raise ValueError(f"decompressed to {o} bytes, header says {out_size}")
    return bytes(out)


def lzf_compress_literal(data: bytes) -> bytes:
    """LZF stream of literal runs only (valid for any decoder; no size gain). For writing tests."""
    chunks = []
    for start in range(0, len(data), 32):
        block = data[start : start + 32]
        chunks.append(bytes([len(block) - 1]) + block)
    return b"".join(chunks)


def _columns_from_records(rec: np.ndarray, header: PcdHeader) -> dict[str, np.ndarray]:
    return {name: rec[name] for name in rec.dtype.names if not name.startswith("__pad")}


def _payload_ascii(raw: bytes, header: PcdHeader, path: Path) -> dict[str, np.ndarray]:
    per_point = sum(header.counts)
    try:
        values = np.array(raw[header.data_offset :].split(), dtype=np.float64)
    except ValueError as err:
        raise DataFileError(f"{path}: corrupt ascii PCD data ({err})") from err
    want = header.points * per_point
    if values.size < want:
        raise DataFileError(
            f"{path}: truncated ascii PCD: {values.size} numbers for {header.points} points x {per_point} values"
        )
    if values.size > want:
        raise DataFileError(f"{path}: corrupt ascii PCD: {values.size} numbers, header says {want}")
    table = values.reshape(header.points, per_point)
    cols: dict[str, np.ndarray] = {}
    start = 0
    for name, size, typ, count in zip(header.fields, header.sizes, header.types, header.counts, strict=True):
        block = table[:, start : start + count]
        start += count
        if name == "_":
            continue
        dt = np.dtype(_TYPES[(typ, size)])
        col = block.astype(dt) if typ == "F" else np.rint(block).astype(dt)
        cols[name] = col[:, 0] if count == 1 else col
    return cols


def _payload_binary(raw: bytes, header: PcdHeader, path: Path) -> dict[str, np.ndarray]:
    dt = header.dtype()
    need = header.points * dt.itemsize
    have = len(raw) - header.data_offset
    if have < need:
        raise DataFileError(f"{path}: truncated binary PCD: {have} bytes of data, {header.points} points need {need}")
    rec = np.frombuffer(raw, dtype=dt, count=header.points, offset=header.data_offset)
    return _columns_from_records(rec, header)


def _payload_compressed(raw: bytes, header: PcdHeader, path: Path) -> dict[str, np.ndarray]:
    off = header.data_offset
    if len(raw) < off + 8:
        raise DataFileError(f"{path}: truncated binary_compressed PCD: no compressed-size words after the header")
    csize, usize = (int(v) for v in np.frombuffer(raw, dtype="<u4", count=2, offset=off))
    dt = header.dtype()
    need = header.points * dt.itemsize
    if usize != need:
        raise DataFileError(
            f"{path}: corrupt binary_compressed PCD: uncompressed size {usize}, {header.points} points need {need}"
        )
    if len(raw) < off + 8 + csize:
        raise DataFileError(
            f"{path}: truncated binary_compressed PCD: {len(raw) - off - 8} bytes of compressed data, header says {csize}"
        )
    _check_ratio(csize, usize, path)
    try:
        flat = lzf_decompress(memoryview(raw)[off + 8 : off + 8 + csize], usize)
    except ValueError as err:
        raise DataFileError(f"{path}: corrupt binary_compressed PCD data ({err})") from err
    # the decompressed block stores each field for all points in turn (structure of arrays)
    buf = np.frombuffer(flat, dtype=np.uint8)
    cols: dict[str, np.ndarray] = {}
    start = 0
    for name, size, typ, count in zip(header.fields, header.sizes, header.types, header.counts, strict=True):
        nbytes = header.points * size * count
        if name != "_":
            col = buf[start : start + nbytes].view("<" + _TYPES[(typ, size)])
            cols[name] = col if count == 1 else col.reshape(header.points, count)
        start += nbytes
    return cols


def _check_ratio(csize: int, usize: int, path: Path) -> None:
    """Refuse a compressed block that claims to unpack to more than :func:`lsn.limits.unpack_bound` allows.

    LZF turns 3 bytes into at most 264, so a real block is never more than 88 times its compressed size.
    """
    if usize > unpack_bound(csize):
        raise DataFileError(
            f"{path}: corrupt binary_compressed PCD: {csize:,} compressed bytes claim to unpack to {usize:,} "
            f"(more than LZF can, or than lsn's bound of {unpack_bound(csize):,}); refused"
        )


def _open3d_columns(path: Path, header: PcdHeader) -> dict[str, np.ndarray] | None:
    """The fields of a binary_compressed PCD decompressed by Open3D, or None when it cannot be trusted.

    Open3D's tensor reader keeps every field; it renames x y z to ``positions``, rgb/rgba
    to ``colors`` (uint8) and normal_x/y/z to ``normals``. Anything unexpected (a field
    missing, another dtype or count) -> None, and the Python decoder takes over.
    """
    import open3d as o3d

    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        pc = o3d.t.io.read_point_cloud(str(path), format="pcd", remove_nan_points=False, remove_infinite_points=False)
    attrs = {key: pc.point[key].numpy() for key in pc.point}
    declared = dict(
        zip(
            header.fields,
            (np.dtype("<" + _TYPES[(t, s)]) for t, s in zip(header.types, header.sizes, strict=True)),
            strict=True,
        )
    )
    groups = {"positions": ("x", "y", "z"), "normals": ("normal_x", "normal_y", "normal_z")}
    cols: dict[str, np.ndarray] = {}
    for key, arr in attrs.items():
        if arr.shape[0] != header.points:
            return None
        if key in groups:
            names = groups[key]
            if arr.shape != (header.points, 3) or any(declared.get(n) != arr.dtype for n in names):
                return None
            cols.update({n: arr[:, k] for k, n in enumerate(names)})
        elif key == "colors":
            packed = [n for n in ("rgb", "rgba") if n in declared]
            if arr.shape != (header.points, 3) or arr.dtype != np.uint8 or len(packed) != 1:
                return None
            cols.update(red=arr[:, 0], green=arr[:, 1], blue=arr[:, 2])
            declared.pop(packed[0])
        else:
            if key not in declared or arr.shape != (header.points, 1) or arr.dtype != declared[key]:
                return None
            cols[key] = arr[:, 0]
    if set(cols) - {"red", "green", "blue"} != set(declared):
        return None
    return cols


def read_pcd(
    path: str | os.PathLike[str], *, organized: bool = False, keep_nan: bool = False, use_open3d: bool = True
) -> Cloud:
    """Read a PCD file (ascii, binary or binary_compressed) into a :class:`~lsn.io.fields.Cloud`.

    Parameters
    ----------
    path : str or PathLike
    organized : bool
        Keep an organized cloud (HEIGHT > 1) as (height, width, 3) with its NaN.
    keep_nan : bool
        For a flat result, keep points whose x, y or z is NaN/inf.
    use_open3d : bool
        Let Open3D's tensor reader decompress binary_compressed files (about 10x
        faster), accepted only when it returns exactly the declared fields and dtypes;
        False always uses the Python LZF decoder.

    Raises
    ------
    DataFileError
        Missing, truncated or corrupt file, corrupt header, or fields without x, y, z.
    """
    p = Path(path)
    with _open(p) as fh:
        raw = fh.read()
    header = _parse_header(raw, p)
    cols = None
    if header.data == "ascii":
        cols = _payload_ascii(raw, header, p)
    elif header.data == "binary":
        cols = _payload_binary(raw, header, p)
    else:
        fast = (
            use_open3d
            and all(c == 1 for c in header.counts)
            and len(set(header.fields)) == len(header.fields)
            and "_" not in header.fields
            and {"x", "y", "z"} <= set(header.fields)
        )
        if fast:
            # check sizes here (Open3D would only log a truncated file) and let it decompress
            off = header.data_offset
            if len(raw) >= off + 8:
                csize, usize = (int(v) for v in np.frombuffer(raw, dtype="<u4", count=2, offset=off))
                if (usize == header.points * header.dtype().itemsize and len(raw) >= off + 8 + csize
                        and usize <= unpack_bound(csize)):
                    cols = _open3d_columns(p, header)
                    if cols is None:
                        log.debug("%s: Open3D could not read it; using the Python LZF decoder", p)
        if cols is None:
            cols = _payload_compressed(raw, header, p)
    return cloud_from_fields(
        cols, width=header.width, height=header.height, path=p, organized=organized, keep_nan=keep_nan
    )


def write_pcd(
    path: Path,
    points: np.ndarray,
    colors: np.ndarray | None,
    labels: np.ndarray | None,
    *,
    binary: bool = True,
    compressed: bool = False,
) -> None:
    """Write a PCD v0.7 file (x y z float32, rgb packed uint32, label int32).

    ``points`` of shape (h, w, 3) is written organized (WIDTH w, HEIGHT h, NaN kept);
    (n, 3) as WIDTH n, HEIGHT 1. The caller (:func:`lsn.io.cloud.write_cloud`) has
    checked the shapes. ``compressed=True`` writes binary_compressed with literal-only
    LZF (readable by PCL and Open3D; no size gain), for testing readers.
    """
    shape = points.shape[:-1]
    height, width = (shape[0], shape[1]) if len(shape) == 2 else (1, shape[0])
    n = width * height
    cols: list[tuple[str, np.ndarray, str, int]] = [
        (a, points.reshape(n, 3)[:, k].astype("<f4"), "F", 4) for k, a in enumerate("xyz")
    ]
    if colors is not None:
        cols.append(("rgb", pack_rgb(colors.reshape(n, 3)).astype("<u4"), "U", 4))
    if labels is not None:
        cols.append(("label", labels.reshape(n).astype("<i4"), "I", 4))
    if binary and compressed:
        data_kind = "binary_compressed"
    elif binary:
        data_kind = "binary"
    else:
        data_kind = "ascii"
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\n"
        f"FIELDS {' '.join(c[0] for c in cols)}\n"
        f"SIZE {' '.join(str(c[3]) for c in cols)}\n"
        f"TYPE {' '.join(c[2] for c in cols)}\n"
        f"COUNT {' '.join('1' for _ in cols)}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data_kind}\n"
    ).encode("ascii")
    if data_kind == "ascii":
        buf = io.StringIO()
        fmt = ["%.9g" if c[2] == "F" else "%d" for c in cols]
        np.savetxt(buf, np.column_stack([c[1].astype(np.float64) for c in cols]), fmt=fmt, delimiter=" ")
        body = buf.getvalue().encode("ascii")
    elif data_kind == "binary":
        rec = np.empty(n, dtype=np.dtype([(c[0], c[1].dtype) for c in cols]))
        for c in cols:
            rec[c[0]] = c[1]
        body = rec.tobytes()
    else:
        flat = b"".join(c[1].tobytes() for c in cols)
        comp = lzf_compress_literal(flat)
        body = np.array([len(comp), len(flat)], dtype="<u4").tobytes() + comp
    path.write_bytes(head + body)
