"""PLY files (ascii, binary little and big endian): the vertex element as a point cloud.

Colours come from ``red green blue`` (uchar -> /255, float as is), labels from an
integer ``label`` property; faces and other elements after the vertices are ignored.
PLY has no organized layout; :func:`write_ply` records one in a comment
(``comment lsn organized WIDTH HEIGHT``) that :func:`read_ply` restores.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError
from lsn.io.fields import Cloud, cloud_from_fields
from lsn.limits import MAX_POINTS

__all__ = ["read_ply", "write_ply"]

_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_MAX_HEADER = 1 << 16


def _parse_header(
    raw: bytes, path: Path
) -> tuple[str, list[tuple[str, int, list[tuple[str, str, bool]]]], tuple[int, int] | None, int]:
    """-> (format, [(element, count, [(property, type, is_list)])], organized layout or None, data offset)."""
    if not raw.startswith(b"ply"):
        raise DataFileError(f"{path}: not a PLY file (does not start with 'ply')")
    end = raw.find(b"end_header", 0, _MAX_HEADER)
    if end < 0:
        raise DataFileError(f"{path}: corrupt or truncated PLY header (no end_header)")
    nl = raw.find(b"\n", end)
    if nl < 0:
        raise DataFileError(f"{path}: truncated PLY file (nothing after end_header)")
    try:
        lines = raw[:end].decode("ascii").splitlines()[1:]
    except UnicodeDecodeError:
        raise DataFileError(f"{path}: corrupt PLY header (binary bytes before end_header)") from None
    fmt = None
    elements: list[tuple[str, int, list[tuple[str, str, bool]]]] = []
    layout = None
    for line in lines:
        tok = line.split()
        if not tok:
            continue
        key = tok[0]
        if key == "format" and len(tok) >= 2:
            fmt = tok[1]
            if fmt not in _FORMATS:
                raise DataFileError(f"{path}: PLY format {fmt!r} is not one of {', '.join(_FORMATS)}")
        elif key == "comment" or key == "obj_info":
            if tok[1:3] == ["lsn", "organized"] and len(tok) == 5 and tok[3].isdigit() and tok[4].isdigit():
                layout = (int(tok[3]), int(tok[4]))
        elif key == "element" and len(tok) == 3:
            try:
                count = int(tok[2])
                if count < 0:
                    raise ValueError(count)
                elements.append((tok[1], count, []))
            except ValueError:
                raise DataFileError(f"{path}: corrupt PLY header line {line!r}") from None
        elif key == "property" and elements:
            if len(tok) == 5 and tok[1] == "list":
                elements[-1][2].append((tok[4], tok[3], True))
            elif len(tok) == 3 and tok[1] in _TYPES:
                elements[-1][2].append((tok[2], tok[1], False))
            else:
                raise DataFileError(f"{path}: corrupt PLY header: unsupported property line {line!r}")
        else:
            raise DataFileError(f"{path}: corrupt PLY header line {line!r}")
    if fmt is None:
        raise DataFileError(f"{path}: corrupt PLY header (no format line)")
    for name, _, props in elements:
        names = [pname for pname, _, _ in props]
        twice = sorted({pname for pname in names if names.count(pname) > 1})
        if twice:
            raise DataFileError(f"{path}: corrupt PLY header: element {name!r} declares property {', '.join(twice)} twice")
    return fmt, elements, layout, nl + 1


def read_ply(path: str | os.PathLike[str], *, organized: bool = False, keep_nan: bool = False) -> Cloud:
    """Read the vertices of a PLY file into a :class:`~lsn.io.fields.Cloud`.

    Raises
    ------
    DataFileError
        Missing, truncated or corrupt file, no vertex element, vertex without x, y, z.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise DataFileError(f"{p}: no such file") from None
    except OSError as err:
        raise DataFileError(f"{p}: cannot read ({err})") from err
    fmt, elements, layout, offset = _parse_header(raw, p)
    names = [e[0] for e in elements]
    if "vertex" not in names:
        raise DataFileError(f"{p}: PLY file without a vertex element (elements: {names})")
    vi = names.index("vertex")
    _, n, props = elements[vi]
    if n > MAX_POINTS:
        raise DataFileError(f"{p}: PLY header claims {n:,} vertices, more than lsn reads ({MAX_POINTS:,}); refused")
    if any(is_list for _, _, is_list in props):
        raise DataFileError(f"{p}: PLY vertex element has list properties; not a point cloud lsn reads")
    before = elements[:vi]
    if fmt == "ascii":
        text = raw[offset:].split(b"\n")
        skip = sum(e[1] for e in before)
        rows = [r for r in text[skip : skip + n]]
        try:
            values = np.array(b" ".join(rows).split(), dtype=np.float64)
        except ValueError as err:
            raise DataFileError(f"{p}: corrupt ascii PLY vertex data ({err})") from err
        if values.size != n * len(props) or len(rows) < n:
            raise DataFileError(
                f"{p}: truncated or corrupt ascii PLY: {values.size} numbers for {n} vertices x {len(props)} properties"
            )
        table = values.reshape(n, len(props))
        cols = {}
        for k, (name, typ, _) in enumerate(props):
            dt = np.dtype(_TYPES[typ])
            cols[name] = table[:, k].astype(dt) if dt.kind == "f" else np.rint(table[:, k]).astype(dt)
    else:
        end = _FORMATS[fmt]
        for name, _, elem_props in before:
            if any(is_list for _, _, is_list in elem_props):
                raise DataFileError(f"{p}: PLY element {name!r} with list properties comes before the vertices")
        offset += sum(cnt * sum(np.dtype(_TYPES[t]).itemsize for _, t, _ in eprops) for _, cnt, eprops in before)
        dt = np.dtype([(name, end + _TYPES[typ]) for name, typ, _ in props])
        need = n * dt.itemsize
        if len(raw) - offset < need:
            raise DataFileError(f"{p}: truncated binary PLY: {len(raw) - offset} bytes for {n} vertices need {need}")
        rec = np.frombuffer(raw, dtype=dt, count=n, offset=offset)
        cols = {name: rec[name] for name in dt.names}
    width, height = (n, 1)
    if layout is not None and layout[0] * layout[1] == n:
        width, height = layout
    return cloud_from_fields(cols, width=width, height=height, path=p, organized=organized, keep_nan=keep_nan)


def write_ply(
    path: Path, points: np.ndarray, colors: np.ndarray | None, labels: np.ndarray | None, *, binary: bool = True
) -> None:
    """Write a PLY file (x y z float, red green blue uchar, label int), binary little endian or ascii.

    Shapes were checked by :func:`lsn.io.cloud.write_cloud`; (h, w, 3) points are written
    flat with an ``lsn organized`` comment.
    """
    shape = points.shape[:-1]
    n = int(np.prod(shape))
    cols: list[tuple[str, np.ndarray, str]] = [
        (a, points.reshape(n, 3)[:, k].astype("<f4"), "float") for k, a in enumerate("xyz")
    ]
    if colors is not None:
        c = np.clip(np.rint(colors.reshape(n, 3) * 255.0), 0, 255).astype(np.uint8)
        cols += [(name, c[:, k], "uchar") for k, name in enumerate(("red", "green", "blue"))]
    if labels is not None:
        cols.append(("label", labels.reshape(n).astype("<i4"), "int"))
    lines = ["ply", f"format {'binary_little_endian' if binary else 'ascii'} 1.0", "comment written by lsn"]
    if len(shape) == 2:
        lines.append(f"comment lsn organized {shape[1]} {shape[0]}")
    lines.append(f"element vertex {n}")
    lines += [f"property {t} {name}" for name, _, t in cols]
    lines.append("end_header")
    head = ("\n".join(lines) + "\n").encode("ascii")
    if binary:
        rec = np.empty(n, dtype=np.dtype([(name, arr.dtype) for name, arr, _ in cols]))
        for name, arr, _ in cols:
            rec[name] = arr
        body = rec.tobytes()
    else:
        buf = io.StringIO()
        fmt = ["%.9g" if t == "float" else "%d" for _, _, t in cols]
        np.savetxt(buf, np.column_stack([arr.astype(np.float64) for _, arr, _ in cols]), fmt=fmt, delimiter=" ")
        body = buf.getvalue().encode("ascii")
    path.write_bytes(head + body)
