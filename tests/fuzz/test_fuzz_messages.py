"""Objects users hand to the detectors: ROS messages built by hand, LaserScans with odd fields; low-level codecs.

``detect`` accepts ``sensor_msgs/PointCloud2`` and ``sensor_msgs/LaserScan`` messages (rosbags
classes); one built in code may hold anything (negative or huge sizes, offsets past the point,
strings, None). A LaserScan whose angles are not angles (inf, 1e300) silently gave 0 legs before.
"""

from __future__ import annotations

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

from lsn.errors import InputError
from lsn.io.inputs import as_points, as_scan
from lsn.io.pcd import lzf_compress_literal, lzf_decompress
from lsn.io.tables import read_csv
from lsn.scan import LaserScan


@pytest.fixture(scope="module")
def ros():
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    return ts.types


def _header(types, stamp=(0, 0)):
    return types["std_msgs/msg/Header"](seq=0, stamp=types["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1]),
                                        frame_id="x")


SIZES = st.one_of(st.integers(-3, 6), st.sampled_from([2**31, 2**32 - 1, 10**12]))


@given(st.data())
def test_pointcloud2_messages(ros, data):
    fields = []
    for name in data.draw(st.lists(st.sampled_from(["x", "y", "z", "rgb", "x", "", "label"]), max_size=5)):
        fields.append(ros["sensor_msgs/msg/PointField"](
            name=name, offset=data.draw(st.one_of(st.sampled_from([0, 4, 8, 12]), SIZES)),
            datatype=data.draw(st.sampled_from([7, 7, 8, 2, 4, 0, 9, 99])), count=data.draw(st.sampled_from([1, 1, 0, 3, 2**32 - 1]))))
    h, w = data.draw(SIZES), data.draw(SIZES)
    step, row = data.draw(st.one_of(st.just(12), SIZES)), data.draw(st.one_of(st.just(12 * max(w, 0)), SIZES))
    payload = data.draw(st.one_of(st.binary(max_size=200).map(lambda b: np.frombuffer(b, np.uint8)),
                                  st.sampled_from([None, "data", [1, 2, 300]])))
    msg = ros["sensor_msgs/msg/PointCloud2"](
        header=_header(ros), height=h, width=w, fields=data.draw(st.sampled_from([fields, fields, None, ["x"]])),
        is_bigendian=data.draw(st.booleans()), point_step=step, row_step=row, data=payload, is_dense=False)
    pts, _ = clean(as_points, msg)
    if pts is not None:
        assert pts.dtype == np.float64 and pts.shape[-1] == 3


ODD = st.sampled_from([0.0, -1.0, np.inf, -np.inf, np.nan, 1e300, 7.0, "a", None])


@given(st.data())
def test_laser_scan_fields_and_messages(ros, data):
    ranges = data.draw(st.sampled_from([np.full(100, 2.0), np.zeros(0), np.full((10, 2), 1.0), ["a"], None,
                                        np.full(5, 3, np.int16)]))
    fields = {"angle_min": -1.0, "angle_increment": 0.01, "range_min": 0.05, "range_max": 8.0, "stamp": 1.0}
    for name in data.draw(st.lists(st.sampled_from(sorted(fields)), max_size=2)):
        fields[name] = data.draw(ODD)
    scan, err = clean(LaserScan, ranges, **fields)
    if scan is not None:
        assert abs(scan.angle_min) <= 2 * np.pi and 0 < abs(scan.angle_increment) <= 2 * np.pi
        assert np.isfinite(scan.stamp) and scan.ranges.ndim == 1
    msg = ros["sensor_msgs/msg/LaserScan"](
        header=data.draw(st.sampled_from([_header(ros, (1, 0)), None])), angle_min=fields["angle_min"], angle_max=1.0,
        angle_increment=fields["angle_increment"], time_increment=0.0, scan_time=0.0, range_min=fields["range_min"],
        range_max=fields["range_max"], ranges=ranges, intensities=data.draw(st.sampled_from([np.zeros(0), np.ones(3), "i"])))
    clean(as_scan, msg)


def test_a_scan_whose_angles_are_not_angles_is_refused():
    # the fuzz finding: angle_min = inf or 1e300 made every beam's direction NaN: 0 legs, no error
    for bad in ({"angle_min": np.inf}, {"angle_min": 1e300}, {"angle_increment": 1e300}, {"stamp": np.inf}):
        kw = {"angle_min": -1.0, "angle_increment": 0.01, **bad}
        with pytest.raises(InputError, match="angle|stamp"):
            LaserScan(np.full(50, 2.0), **kw)


@given(st.binary(max_size=300), st.one_of(st.integers(-5, 400), st.sampled_from([2**31, 2**40])))
def test_lzf_streams(data, size):
    out, _ = clean(lzf_decompress, data, size)
    assert out is None or len(out) == size


def test_lzf_round_trip_and_bounds():
    raw = bytes(range(256)) * 3
    assert lzf_decompress(lzf_compress_literal(raw), len(raw)) == raw
    for size in (-1, 2**40):
        with pytest.raises(InputError, match="decompressed size"):
            lzf_decompress(b"\x00a", size)


@given(st.binary(max_size=200))
def test_csv_tables(tmp_path_factory, raw):
    path = tmp_path_factory.mktemp("csv") / "t.csv"
    path.write_bytes(raw)
    clean(read_csv, path)
