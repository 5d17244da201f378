"""ROS bags whose records lie: compressed chunks that are bombs, and valid bags with bytes flipped or cut.

A ROS 1 bag is a sequence of records (header fields ``name=value``, then data); a chunk record
holds the messages, raw, bz2- or lz4-packed. rosbags unpacks a chunk in one call, so a chunk of a
few hundred kB can claim gigabytes; lsn bounds it (:func:`lsn.limits.unpack_bound`). Every
reader of lsn.io.bag gives its result or a DataFileError on any damage to a valid bag.
"""

from __future__ import annotations

import bz2
import struct
from functools import partial

import lz4.frame
import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

from lsn.errors import DataFileError
from lsn.io import bag
from lsn.io.tf import read_transforms
from lsn.scan import LaserScan


def records(raw: bytes) -> list[tuple[int, dict[bytes, bytes], int, int]]:
    """(start, header fields, data start, data length) of every record of a ROS 1 bag."""
    out, pos = [], 13  # after b"#ROSBAG V2.0\n"
    while pos < len(raw):
        hl = struct.unpack_from("<I", raw, pos)[0]
        head, fields, i = raw[pos + 4 : pos + 4 + hl], {}, 0
        while i < hl:
            fl = struct.unpack_from("<I", head, i)[0]
            k, v = head[i + 4 : i + 4 + fl].split(b"=", 1)
            fields[k] = v
            i += 4 + fl
        dl = struct.unpack_from("<I", raw, pos + 4 + hl)[0]
        out.append((pos, fields, pos + 8 + hl, dl))
        pos += 8 + hl + dl
    return out


def record(fields: dict[bytes, bytes], data: bytes) -> bytes:
    head = b"".join(struct.pack("<I", len(k) + 1 + len(v)) + k + b"=" + v for k, v in fields.items())
    return struct.pack("<I", len(head)) + head + struct.pack("<I", len(data)) + data


def recompress_chunk(raw: bytes, compression: bytes, packed: bytes, size: int) -> bytes:
    """The bag ``raw`` (one uncompressed chunk) with that chunk's data replaced by ``packed``, declared ``compression``.

    The chunk keeps its place (the chunk index points at it); the index position in the bag
    header moves by the change in length.
    """
    recs = records(raw)
    (h0, hdr, _, _), (c0, chdr, cdata, clen) = recs[0], recs[1]
    assert hdr[b"op"] == b"\x03" and chdr[b"op"] == b"\x05" and chdr[b"compression"] == b"none"
    new = record({b"op": b"\x05", b"compression": compression, b"size": struct.pack("<I", size)}, packed)
    delta = len(new) - (cdata + clen - c0)
    index_pos = struct.unpack("<Q", hdr[b"index_pos"])[0] + delta
    head = raw[h0:c0].replace(hdr[b"index_pos"], struct.pack("<Q", index_pos), 1)
    return raw[:h0] + head + new + raw[cdata + clen :]


@pytest.fixture(scope="module")
def scan_bag(tmp_path_factory) -> bytes:
    scans = [LaserScan(np.linspace(0.5, 4.0, 40), -1.0, 0.05, 0.05, 8.0, stamp=1.0 + 0.1 * i) for i in range(4)]
    return bag.write_scans(tmp_path_factory.mktemp("bag") / "s.bag", "/scan", scans).read_bytes()


def _chunk_data(raw: bytes) -> bytes:
    _, _, start, n = records(raw)[1]
    return raw[start : start + n]


def test_an_honest_recompressed_chunk_reads_back(tmp_path, scan_bag):
    # the helper writes bags rosbags reads: the same scans from an lz4 and a bz2 chunk
    want = [s.ranges for s in bag.read_scans(_write(tmp_path / "s.bag", scan_bag), "/scan")]
    data = _chunk_data(scan_bag)
    for comp, packed in ((b"lz4", lz4.frame.compress(data)), (b"bz2", bz2.compress(data))):
        got = bag.read_scans(_write(tmp_path / f"{comp.decode()}.bag", recompress_chunk(scan_bag, comp, packed, len(data))),
                             "/scan")
        assert [np.allclose(a, b.ranges, atol=1e-6) for a, b in zip(want, got)] == [True] * 4


def _write(path, raw: bytes):
    path.write_bytes(raw)
    return path


@pytest.fixture(scope="module")
def bomb_chunks(scan_bag) -> dict[bytes, tuple[bytes, int]]:
    """The scan bag's chunk followed by 200 MiB (lz4) or 100 MiB (bz2, 100 streams of 1 MiB) of zeros, packed."""
    data = _chunk_data(scan_bag)
    c = lz4.frame.LZ4FrameCompressor()
    zeros = bytes(1 << 20)
    lz = c.begin() + c.compress(data) + b"".join(c.compress(zeros) for _ in range(200)) + c.flush()
    one = bz2.compress(zeros)
    bz = bz2.compress(data) + one * 100
    return {b"lz4": (lz, len(data) + 200 * len(zeros)), b"bz2": (bz, len(data) + 100 * len(zeros))}


@pytest.mark.parametrize("compression", [b"lz4", b"bz2"])
@pytest.mark.parametrize("declared", ["honest", "small"])
def test_a_chunk_bomb_is_refused_before_it_unpacks(tmp_path, scan_bag, bomb_chunks, compression, declared):
    # the fuzz finding's class: a bag of under 1 MB whose one chunk unpacks to 100-200 MiB (the
    # memory limit of the suite would let 1 GiB through; the bound is 100 times the packed size)
    packed, size = bomb_chunks[compression]
    path = _write(tmp_path / "bomb.bag", recompress_chunk(scan_bag, compression, packed,
                                                           size if declared == "honest" else 1000))
    assert path.stat().st_size < 1_000_000
    assert bag.list_topics(path) == {"/scan": "sensor_msgs/msg/LaserScan"}  # the index is fine
    for read in (lambda p: bag.read_scans(p, "/scan"), lambda p: bag.read_messages(p, "/scan")):
        with pytest.raises(DataFileError, match="would unpack to more than"):
            list(read(path))


def test_a_truncated_compressed_chunk_is_a_data_file_error(tmp_path, scan_bag):
    data = _chunk_data(scan_bag)
    for comp, packed in ((b"lz4", lz4.frame.compress(data)), (b"bz2", bz2.compress(data))):
        path = _write(tmp_path / "cut.bag", recompress_chunk(scan_bag, comp, packed[: len(packed) // 2], len(data)))
        with pytest.raises(DataFileError):
            bag.read_scans(path, "/scan")


@pytest.fixture(scope="module")
def valid_bags(tmp_path_factory, scan_bag) -> dict[str, bytes]:
    """Valid bags lsn writes: scans (raw and lz4 chunk) and point clouds."""
    folder = tmp_path_factory.mktemp("valid-bags")
    rng = np.random.default_rng(0)
    clouds = [(1.0 + 0.1 * i, rng.normal(size=(3, 4, 3))) for i in range(2)]
    data = _chunk_data(scan_bag)
    return {
        "scans": scan_bag,
        "scans_lz4": recompress_chunk(scan_bag, b"lz4", lz4.frame.compress(data), len(data)),
        "clouds": bag.write_pointclouds(folder / "c.bag", "/points", clouds).read_bytes(),
    }


READERS = {
    "list_topics": bag.list_topics,
    "message_count": partial(bag.message_count, topic="/scan"),
    "read_scans": partial(bag.read_scans, topic="/scan"),
    "read_scans_record": partial(bag.read_scans, topic="/scan", stamp="record"),
    "read_pointclouds": partial(bag.read_pointclouds, topic="/points", organized=True),
    "read_pose_arrays": partial(bag.read_pose_arrays, topic="/scan"),
    "read_person_tracks": partial(bag.read_person_tracks, topic="/scan"),
    "read_transforms": read_transforms,
}


@given(st.data())
def test_damaged_bags(tmp_path_factory, valid_bags, data):
    name = data.draw(st.sampled_from(sorted(valid_bags)))
    raw = bytearray(valid_bags[name])
    how = data.draw(st.sampled_from(["flip", "flip", "truncate", "both", "lengths"]))
    if how in ("flip", "both"):
        for _ in range(data.draw(st.integers(1, 12))):
            raw[data.draw(st.integers(13, len(raw) - 1))] = data.draw(st.integers(0, 255))
    if how in ("truncate", "both"):
        raw = raw[: data.draw(st.integers(13, len(raw) - 1))]
    if how == "lengths":  # a header or data length that claims up to 4 GiB
        start, _, dstart, _ = data.draw(st.sampled_from(records(bytes(raw))))
        at = data.draw(st.sampled_from([start, dstart - 4]))
        struct.pack_into("<I", raw, at, data.draw(st.sampled_from([0, 1, 2**31, 2**32 - 1, len(raw)])))
    path = tmp_path_factory.mktemp("damaged") / "b.bag"
    path.write_bytes(bytes(raw))
    for read in READERS.values():
        result, _ = clean(read, path)
        if isinstance(result, list) and result and isinstance(result[0], LaserScan):
            assert all(s.ranges.ndim == 1 and np.isfinite(s.stamp) for s in result)


# ------------------------------------------------------------------ ROS 2 folders


LAUGHS = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi")
) + "rosbag2_bagfile_information: *i\n"


@given(st.sampled_from(["", "null", "[", LAUGHS, "rosbag2_bagfile_information: {version: 99}\n",
                        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths: "
                        "[../../x.db3]\n  topics_with_message_count: []\n  duration: {nanoseconds: 0}\n"
                        "  starting_time: {nanoseconds_since_epoch: 0}\n  message_count: 0\n",
                        "\x00\xff", "key: " + "[" * 5000 + "]" * 5000]))
def test_ros2_metadata(tmp_path_factory, text):
    folder = tmp_path_factory.mktemp("ros2")
    (folder / "metadata.yaml").write_bytes(text.encode("utf-8", "surrogateescape"))
    for read in READERS.values():
        clean(read, folder)


def test_a_huge_ros2_metadata_file_is_refused_before_parsing(tmp_path):
    (tmp_path / "metadata.yaml").write_bytes(b"# " + b"x" * (17 << 20) + b"\n")
    with pytest.raises(DataFileError, match="metadata.yaml: a ROS 2 bag metadata file of .* more than lsn.s bound"):
        bag.list_topics(tmp_path)
    for text, match in ((LAUGHS, "anchors or aliases"), ("key: " + "[" * 5000 + "]" * 5000, "nested too deeply")):
        (tmp_path / "metadata.yaml").write_text(text)
        with pytest.raises(DataFileError, match=match):
            bag.list_topics(tmp_path)
