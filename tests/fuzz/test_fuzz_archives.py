"""Hostile archives: npz files (clouds, sequences, model files) and zipped bags.

Deflate bombs, zip headers that lie about sizes, members that are not arrays, pickles, unsafe
member paths, truncations. Readers refuse them with a DataFileError before unpacking, and a
refused or broken zipped bag leaves nothing in the cache.
"""

from __future__ import annotations

import io
import struct
import zipfile
import zlib

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

from lsn.errors import DataFileError
from lsn.io import bag
from lsn.io.cloud import read_cloud
from lsn.io.sequence import load_sequence
from lsn.npz import read_npz

pytestmark = pytest.mark.filterwarnings("ignore:Duplicate name")

DTYPES = st.sampled_from(["<f8", "<f4", "<i8", "|u1", "|b1", ">f8", "<c16", "|O", "<U4", "|V8"])
SHAPES = st.lists(st.one_of(st.integers(0, 4), st.sampled_from([10**6, 2**31, 10**12])), min_size=0, max_size=4)


def npy_member(descr: str, shape: tuple[int, ...], payload: bytes, version: tuple[int, int] = (1, 0)) -> bytes:
    """An .npy header of any dtype and shape (it may lie) followed by ``payload``."""
    buf = io.BytesIO()
    header = {"descr": descr, "fortran_order": False, "shape": tuple(shape)}
    if version == (1, 0):
        np.lib.format.write_array_header_1_0(buf, header)
    else:
        np.lib.format.write_array_header_2_0(buf, header)
    return buf.getvalue() + payload


@st.composite
def npz_archives(draw) -> bytes:
    """A zip of members named like arrays (points, poses, clouds, meta_json ...) with lying or odd headers."""
    out = io.BytesIO()
    method = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    with zipfile.ZipFile(out, "w", method) as zf:
        for _ in range(draw(st.integers(0, 4))):
            name = draw(st.sampled_from(["points.npy", "colors.npy", "labels.npy", "poses.npy", "clouds.npy",
                                         "meta_json.npy", "readme.txt", "points.npy", "../x.npy"]))
            kind = draw(st.integers(0, 3))
            if kind == 0:  # a real array
                arr = np.asarray(draw(st.lists(st.floats(allow_nan=True), max_size=12)), dtype=np.float64)
                shape = draw(st.sampled_from([(-1,), (-1, 3), (1, -1, 3)]))
                try:
                    arr = arr.reshape(shape)
                except ValueError:
                    pass
                b = io.BytesIO()
                np.save(b, arr)
                data = b.getvalue()
            elif kind == 1:  # a header that may lie about shape and dtype
                data = npy_member(draw(DTYPES), tuple(draw(SHAPES)), draw(st.binary(max_size=64)),
                                  draw(st.sampled_from([(1, 0), (2, 0)])))
            elif kind == 2:
                data = b"\x93NUMPY" + draw(st.binary(max_size=40))
            else:
                data = draw(st.binary(max_size=64))
            zf.writestr(name, data)
    raw = out.getvalue()
    if draw(st.booleans()) and raw:
        raw = raw[: draw(st.integers(0, len(raw)))]
    return raw


@given(npz_archives())
def test_npz_archives(tmp_path_factory, raw):
    folder = tmp_path_factory.mktemp("npz")
    path = folder / "a.npz"
    path.write_bytes(raw)
    clean(read_npz, path)
    clean(read_cloud, path, organized=True)
    clean(load_sequence, path)


def _lie_about_size(raw: bytes, name: bytes, size: int) -> bytes:
    """Set the uncompressed size of member ``name`` in its local header and the central directory."""
    data = bytearray(raw)
    for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        pos = 0
        while (pos := data.find(sig, pos)) >= 0:
            n = struct.unpack_from("<H", data, pos + (26 if sig == b"PK\x03\x04" else 28))[0]
            start = pos + (30 if sig == b"PK\x03\x04" else 46)
            if bytes(data[start : start + n]) == name:
                struct.pack_into("<I", data, pos + off, size)
            pos += 4
    return bytes(data)


@pytest.fixture(scope="module")
def bomb_member() -> bytes:
    """200 MiB of zeros deflated (about 200 kB): a ratio of 1000."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    chunk = bytes(1 << 20)
    return b"".join(c.compress(chunk) for _ in range(200)) + c.flush()


def _zip_with_raw_member(name: str, deflated: bytes, size: int, crc: int = 0) -> bytes:
    """A zip holding one deflated member written by hand (its sizes as given)."""
    n = name.encode()
    local = struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 8, 0, 0, crc, len(deflated), size, len(n), 0) + n
    central = struct.pack("<4sHHHHHHIIIHHHHHII", b"PK\x01\x02", 20, 20, 0, 8, 0, 0, crc, len(deflated), size, len(n),
                          0, 0, 0, 0, 0, 0) + n
    end = struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, 1, 1, len(central), len(local) + len(deflated), 0)
    return local + deflated + central + end


def test_a_deflate_bomb_is_refused_before_unpacking(tmp_path, bomb_member):
    head = npy_member("<f8", (200 * (1 << 20) // 8,), b"")
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    body = c.compress(head) + c.flush(zlib.Z_FULL_FLUSH)
    path = tmp_path / "bomb.npz"
    path.write_bytes(_zip_with_raw_member("points.npy", body + bomb_member, len(head) + 200 * (1 << 20)))
    assert path.stat().st_size < 1_000_000
    for reader in (read_npz, read_cloud, load_sequence):
        with pytest.raises(DataFileError, match="would unpack to"):
            reader(path)


def test_a_zip_header_claiming_4_gib_is_refused(tmp_path):
    buf = io.BytesIO()
    np.savez_compressed(buf, points=np.zeros((10, 3)))
    raw = _lie_about_size(buf.getvalue(), b"points.npy", 4 * 1024**3 - 1)
    path = tmp_path / "lie.npz"
    path.write_bytes(raw)
    with pytest.raises(DataFileError, match="would unpack to 4,294,967,295 bytes"):
        read_cloud(path)


def test_a_member_that_unpacks_to_more_than_its_header_says_is_refused(tmp_path, bomb_member):
    # the header says 1 kB; the stream holds 200 MiB: zipfile stops at the header's size and the CRC fails
    path = tmp_path / "short.npz"
    path.write_bytes(_zip_with_raw_member("points.npy", bomb_member, 1000))
    with pytest.raises(DataFileError):
        read_npz(path)


# ------------------------------------------------------------------ zipped bags


def _cache_leftovers(cache) -> list:
    bags = cache / "bags"
    return sorted(p.name for p in bags.iterdir()) if bags.is_dir() else []


def test_a_zipped_bag_bomb_is_refused_and_leaves_nothing(tmp_path, bomb_member, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("LSN_CACHE_DIR", str(cache))
    z = tmp_path / "bomb.bag.zip"
    z.write_bytes(_zip_with_raw_member("bomb.bag", bomb_member, 200 * (1 << 20)))
    with pytest.raises(DataFileError, match="would unpack to 209,715,200 bytes"):
        bag.list_topics(z)
    assert _cache_leftovers(cache) == []
    # a header that claims little but a stream that holds much: refused while writing, removed
    z2 = tmp_path / "liar.bag.zip"
    z2.write_bytes(_zip_with_raw_member("liar.bag", bomb_member, 1000))
    with pytest.raises(DataFileError):
        bag.list_topics(z2)
    assert _cache_leftovers(cache) == []


@given(st.data())
def test_zipped_bags(tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("zbag")
    cache = folder / "cache"
    names = data.draw(st.lists(st.sampled_from(["a.bag", "../evil.bag", "/abs.bag", "d/", "d/x.bag", "metadata.yaml",
                                                "b.db3", "readme"]), max_size=3))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for n in names:
            body = b"#ROSBAG V2.0\n" + data.draw(st.binary(max_size=80)) if data.draw(st.booleans()) else data.draw(
                st.binary(max_size=80))
            zf.writestr(n, body)
    raw = buf.getvalue()
    if data.draw(st.booleans()):
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    z = folder / "x.bag.zip"
    z.write_bytes(raw)
    import os

    old = os.environ.get("LSN_CACHE_DIR")
    os.environ["LSN_CACHE_DIR"] = str(cache)
    try:
        _, err = clean(bag.list_topics, z)
        clean(bag.read_scans, z, "/scan")
    finally:
        if old is None:
            del os.environ["LSN_CACHE_DIR"]
        else:
            os.environ["LSN_CACHE_DIR"] = old
    assert not [p for p in _cache_leftovers(cache) if p.startswith(".")], "a temporary unzip folder was left behind"
    assert not (folder / "evil.bag").exists() and not (cache.parent / "evil.bag").exists()


@given(st.binary(max_size=400), st.sampled_from([".bag", ".db3", ".mcap"]), st.booleans())
def test_bag_files(tmp_path_factory, raw, suffix, magic):
    path = tmp_path_factory.mktemp("bag") / f"x{suffix}"
    path.write_bytes((b"#ROSBAG V2.0\n" if magic else b"") + raw)
    clean(bag.list_topics, path)
    clean(bag.read_scans, path, "/scan")
    clean(bag.read_pointclouds, path, "/points")
