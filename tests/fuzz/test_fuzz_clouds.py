"""Cloud files (PCD, PLY, npz): malformed headers, lying sizes, truncations and flipped bytes.

Every file is read with ``read_cloud`` (flat and organised) and gives a cloud or a
DataFileError; never a traceback, never an allocation above 1 GiB (the suite's memory limit).
"""

from __future__ import annotations

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

from lsn.errors import DataFileError
from lsn.io.cloud import read_cloud, write_cloud
from lsn.io.pcd import read_pcd

HUGE = st.sampled_from([10**6, 2**31 - 1, 2**32, 10**12, 10**18])
SMALL_OR_HUGE = st.one_of(st.integers(0, 6), HUGE, st.integers(-3, -1))
NAMES = st.sampled_from(["x", "y", "z", "rgb", "rgba", "label", "_", "intensity", "normal_x"])


def _check_cloud(cloud) -> None:
    """A cloud that was read is consistent: (n, 3) or (h, w, 3) float64, flat clouds finite."""
    pts = cloud.points
    assert pts.dtype == np.float64 and pts.shape[-1] == 3 and pts.ndim in (2, 3)
    if pts.ndim == 2:
        assert np.isfinite(pts).all()
    for arr in (cloud.colors, cloud.labels):
        assert arr is None or arr.shape[: pts.ndim - 1] == pts.shape[:-1]


def _read_both(path) -> None:
    for organized in (False, True):
        cloud, _ = clean(read_cloud, path, organized=organized)
        if cloud is not None:
            _check_cloud(cloud)
    if path.suffix == ".pcd":
        clean(read_pcd, path, use_open3d=False)


@st.composite
def pcd_files(draw) -> bytes:
    n = draw(st.integers(0, 5))
    fields = draw(st.lists(NAMES, min_size=0, max_size=5)) if draw(st.booleans()) else ["x", "y", "z"]
    sizes = draw(st.lists(st.sampled_from([1, 2, 4, 8, 0, 3, 16]), min_size=len(fields), max_size=len(fields)))
    types = draw(st.lists(st.sampled_from(["F", "I", "U", "Q"]), min_size=len(fields), max_size=len(fields)))
    counts = draw(st.lists(SMALL_OR_HUGE, min_size=len(fields), max_size=len(fields)))
    if draw(st.booleans()):  # mostly well-typed fields, so the payload code runs
        sizes, types, counts = [4] * len(fields), ["F"] * len(fields), [draw(st.sampled_from([1, 1, 1, 0, 2, 10**9]))
                                                                         for _ in fields]
    width = draw(st.one_of(st.just(n), SMALL_OR_HUGE))
    height = draw(st.one_of(st.just(1), SMALL_OR_HUGE))
    lines = ["# .PCD v0.7", "VERSION 0.7", "FIELDS " + " ".join(fields), "SIZE " + " ".join(map(str, sizes)),
             "TYPE " + " ".join(types)]
    if draw(st.booleans()):
        lines.append("COUNT " + " ".join(map(str, counts)))
    lines += [f"WIDTH {width}", f"HEIGHT {height}"]
    if draw(st.booleans()):
        lines.append(f"POINTS {draw(st.one_of(st.just(width * height), SMALL_OR_HUGE))}")
    kind = draw(st.sampled_from(["ascii", "binary", "binary_compressed", "zip"]))
    lines.append(f"DATA {kind}")
    head = ("\n".join(lines) + "\n").encode()
    if kind == "ascii":
        body = " ".join(draw(st.lists(st.sampled_from(["0", "1.5", "-2", "nan", "inf", "1e308", "x", "\n"]),
                                      max_size=40))).encode()
    elif kind == "binary_compressed":
        sizes_words = np.array([draw(st.integers(0, 2**32 - 1)), draw(st.integers(0, 2**32 - 1))], dtype="<u4")
        if draw(st.booleans()):  # the honest uncompressed size of the declared points
            rec = sum(s * max(c, 0) for s, c in zip(sizes, counts))
            sizes_words[1] = min(rec * width * height, 2**32 - 1)
        body = sizes_words.tobytes() + draw(st.binary(max_size=200))
    else:
        body = draw(st.binary(max_size=300))
    return head + body


@given(pcd_files())
def test_pcd_headers_and_payloads(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("pcd") / "f.pcd"
    path.write_bytes(data)
    _read_both(path)


@st.composite
def ply_files(draw) -> bytes:
    fmt = draw(st.sampled_from(["ascii", "binary_little_endian", "binary_big_endian", "binary_middle_endian"]))
    lines = ["ply", f"format {fmt} 1.0"]
    for _ in range(draw(st.integers(0, 3))):
        name = draw(st.sampled_from(["vertex", "face", "edge", "vertex"]))
        count = draw(st.one_of(st.integers(0, 6), HUGE, st.integers(-2, -1)))
        lines.append(f"element {name} {count}")
        for _ in range(draw(st.integers(0, 4))):
            if draw(st.integers(0, 5)) == 0:
                lines.append(f"property list {draw(st.sampled_from(['uchar', 'int', 'bogus']))} int vertex_indices")
            else:
                lines.append(f"property {draw(st.sampled_from(['float', 'double', 'uchar', 'int', 'char', 'fl']))} "
                             f"{draw(st.sampled_from(['x', 'y', 'z', 'red', 'label', 'x']))}")
    if draw(st.booleans()):
        lines.append(f"comment lsn organized {draw(SMALL_OR_HUGE)} {draw(SMALL_OR_HUGE)}")
    lines.append("end_header")
    head = ("\n".join(lines) + "\n").encode()
    if fmt == "ascii":
        body = "\n".join(" ".join(draw(st.lists(st.sampled_from(["0", "1", "-1.5", "nan", "1e400", "q"]), max_size=5)))
                         for _ in range(draw(st.integers(0, 8)))).encode()
    else:
        body = draw(st.binary(max_size=300))
    return head + body


@given(ply_files())
def test_ply_headers_and_payloads(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("ply") / "f.ply"
    path.write_bytes(data)
    _read_both(path)


@pytest.fixture(scope="module")
def valid_clouds(tmp_path_factory) -> dict[str, bytes]:
    """Small valid files of every kind lsn writes: (4 x 5) organised with NaN, colours and labels."""
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(4, 5, 3))
    pts[0, :2] = np.nan
    colors = rng.uniform(size=(4, 5, 3))
    labels = rng.integers(-1, 3, size=(4, 5))
    folder = tmp_path_factory.mktemp("valid")
    out = {}
    for name, kw in [("b.pcd", {}), ("a.pcd", {"binary": False}), ("b.ply", {}), ("a.ply", {"binary": False}),
                     ("c.npz", {})]:
        out[name] = write_cloud(folder / name, pts, colors, labels, **kw).read_bytes()
    from lsn.io.pcd import write_pcd

    write_pcd(folder / "z.pcd", pts, colors, labels, compressed=True)
    out["z.pcd"] = (folder / "z.pcd").read_bytes()
    return out


@given(st.data())
def test_truncated_and_flipped_files(tmp_path_factory, valid_clouds, data):
    name = data.draw(st.sampled_from(sorted(valid_clouds)))
    raw = bytearray(valid_clouds[name])
    how = data.draw(st.sampled_from(["truncate", "flip", "both"]))
    if how in ("flip", "both"):
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    if how in ("truncate", "both"):
        raw = raw[: data.draw(st.integers(0, len(raw) - 1))]
    path = tmp_path_factory.mktemp("cut") / name
    path.write_bytes(bytes(raw))
    _read_both(path)


def test_a_160_byte_pcd_claiming_gigabytes_is_refused_before_allocating(tmp_path):
    # the fuzz finding: a compressed PCD whose header and size words claim 3.7 GB took 3.7 GB
    path = tmp_path / "bomb.pcd"
    n = 300_000_000
    head = (f"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\nPOINTS {n}\n"
            "DATA binary_compressed\n").encode()
    path.write_bytes(head + np.array([16, 12 * n], dtype="<u4").tobytes() + bytes(16))
    assert path.stat().st_size < 200
    for use_open3d in (True, False):
        with pytest.raises(DataFileError, match="more than lsn reads|refused"):
            read_pcd(path, use_open3d=use_open3d)


@pytest.mark.parametrize(
    ("header", "match"),
    [
        ("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nWIDTH 2\nHEIGHT 1\nDATA ascii\n", r"COUNT 1 0 1 \(each must be >= 1\)"),
        ("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 2000000000\nWIDTH 2\nHEIGHT 1\nDATA binary\n", "bytes per point"),
        ("FIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n", "field.* x declared twice"),
    ],
)
def test_pcd_counts_and_duplicates(tmp_path, header, match):
    path = tmp_path / "h.pcd"
    path.write_text("VERSION 0.7\n" + header + "0 0 0 0\n0 0 0 0\n")
    with pytest.raises(DataFileError, match=match):
        read_cloud(path)


def test_ply_duplicated_property_is_refused(tmp_path):
    path = tmp_path / "d.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                    "property float x\nend_header\n0 0 0 0\n")
    with pytest.raises(DataFileError, match="declares property x twice"):
        read_cloud(path)
