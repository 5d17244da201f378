"""lsn.io.bag on every shared bag, on bags written here, and on broken bags."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from lsn.data import cache_dir
from lsn.errors import DataFileError, InputError
from lsn.io import bag
from lsn.scan import LaserScan

LEG = ("laser", "leg_tracker")
POSITIVE_COUNTS = {1: 197, 2: 83, 3: 175, 4: 295, 6: 187, 7: 267}  # scans per positive bag (sum 1,204)
BENCH = ("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")


@pytest.fixture(scope="session")
def positive(real_file) -> dict[int, list[tuple[LaserScan, np.ndarray]]]:
    return {i: bag.read_labelled_scans(real_file(*LEG, f"positive_{i}_extracted.bag")) for i in POSITIVE_COUNTS}


@pytest.fixture(scope="session")
def benchmark(real_file) -> list[tuple[LaserScan, list[tuple[int, np.ndarray]]]]:
    return bag.read_scans_with_tracks(real_file(*BENCH), "/scan_base2", "/ground_truth_people_tracks")


# ------------------------------------------------------------------ the shared bags


def test_positive_bags_give_1204_scans_and_1852_legs(positive):
    assert {i: len(v) for i, v in positive.items()} == POSITIVE_COUNTS
    pairs = [p for v in positive.values() for p in v]
    assert len(pairs) == 1204
    assert sum(len(legs) for _, legs in pairs) == 1852
    for scan, legs in pairs:
        assert scan.n_beams == 768
        assert legs.shape[1] == 2
        assert scan.range_max == pytest.approx(11.0)
        assert np.degrees(scan.angle_increment) == pytest.approx(0.3516, abs=1e-3)
        assert np.degrees(scan.angle_increment * (scan.n_beams - 1)) == pytest.approx(270.0, abs=0.5)


def test_positive_legs_lie_on_their_scan(positive):
    # the pairing is right: every labelled leg centre is a few cm from a beam of its own scan,
    # and within the +-15 deg, 5 m window the labeller used
    for scan, legs in (p for v in positive.values() for p in v):
        pts = scan.points()
        for leg in legs:
            assert np.min(np.linalg.norm(pts - leg, axis=1)) < 0.1
        assert np.all(np.linalg.norm(legs, axis=1) < 5.5)
        assert np.all(np.abs(np.degrees(np.arctan2(legs[:, 1], legs[:, 0]))) < 20.0)


def test_positive_bag_topics_and_pose_arrays(real_file):
    path = real_file(*LEG, "positive_2_extracted.bag")
    assert bag.list_topics(path) == {
        "/leg_cluster_positions": "geometry_msgs/msg/PoseArray",
        "/training_scan": "sensor_msgs/msg/LaserScan",
        "/visualization_marker_array": "visualization_msgs/msg/MarkerArray",
    }
    poses = bag.read_pose_arrays(path, "/leg_cluster_positions", dims=3)
    assert len(poses) == 83
    stamps = np.array([t for t, _ in poses])
    assert np.all(np.diff(stamps) >= 0) and stamps[0] > 1e9  # header stamp 0 -> record time
    assert all(p.shape[1] == 3 and np.all(p[:, 2] == 0.0) for _, p in poses)


def test_negative_bag_has_three_scan_topics(real_file):
    path = real_file(*LEG, "negative_2.bag")
    topics = bag.list_topics(path)
    assert topics == {t: "sensor_msgs/msg/LaserScan" for t in ("/left_scan", "/rear_scan", "/right_scan")}
    counts = {t: bag.message_count(path, t) for t in topics}
    assert counts == {"/left_scan": 435, "/rear_scan": 435, "/right_scan": 434}
    scans = bag.read_scans(path, "/right_scan")
    assert len(scans) == 434
    assert all(s.n_beams == scans[0].n_beams for s in scans)


def test_demo_bag_and_no_returns(real_file):
    path = real_file(*LEG, "demo_stationary_simple_environment.bag")
    scans = bag.read_scans(path, "/scan")
    assert len(scans) == 1265
    s = scans[0]
    assert {x.n_beams for x in scans} == {512}
    assert s.range_max == pytest.approx(5.6)
    assert np.degrees(s.angle_increment * 511) == pytest.approx(180.0, abs=0.5)
    r = np.concatenate([x.ranges for x in scans])
    # raw ranges are kept: inf and NaN no-returns are still there and are not valid
    assert np.isinf(r).sum() > 0 and np.isnan(r).sum() > 0
    valid = np.concatenate([x.valid() for x in scans])
    assert not valid[~np.isfinite(r)].any()
    assert np.all(r[valid] <= 5.6 + 1e-6)
    stamps = np.array([x.stamp for x in scans])
    assert np.all(np.diff(stamps) > 0)
    assert next(bag.iter_scans(path, "/scan")).stamp == s.stamp


def test_benchmark_zip_scans_and_ground_truth(benchmark, real_file):
    assert len(benchmark) == 7170
    assert {s.n_beams for s, _ in benchmark} == {245}
    s = benchmark[0][0]
    assert np.degrees(s.angle_min) == pytest.approx(-34.45, abs=0.01)
    assert np.degrees(s.angles()[-1]) == pytest.approx(51.33, abs=0.01)
    assert s.range_max == pytest.approx(5.6)
    assert s.frame_id == "base_laser_link"
    n_people = [len(people) for _, people in benchmark]
    assert n_people.count(1) == 6179 and n_people.count(0) == 991
    assert {pid for _, people in benchmark for pid, _ in people} == {2}
    first = benchmark[0][1][0][1]
    np.testing.assert_allclose(first, [1.1846654415130615, 0.20929169654846191])


def test_benchmark_person_tracks_and_generic_messages(real_file, benchmark):
    path = real_file(*BENCH)
    tracks = bag.read_person_tracks(path, "/ground_truth_people_tracks")
    assert len(tracks) == 6179
    assert {pid for _, pid, _ in tracks} == {2}
    t0, msg = next(bag.read_messages(path, "/ground_truth_people_tracks"))
    assert msg.id == 2 and msg.pose.position.x == pytest.approx(1.1846654415130615)
    assert t0 == pytest.approx(tracks[0][0])
    # same people, same order, as read_scans_with_tracks
    paired = [xy for _, people in benchmark for _, xy in people]
    np.testing.assert_array_equal(np.array(paired), np.array([xy for _, _, xy in tracks]))


def test_zip_is_unzipped_once_into_cache(real_file):
    zpath = real_file(*BENCH)
    first = bag.open_bag_file(zpath)
    assert first.is_relative_to(cache_dir()) and first.suffix == ".bag"
    mtime = first.stat().st_mtime_ns
    assert bag.open_bag_file(zpath) == first and first.stat().st_mtime_ns == mtime
    assert not (zpath.parent / "person_following_outdoor_1.bag").exists()


# ------------------------------------------------------------------ round trips


def _scans() -> list[LaserScan]:
    rng = np.random.default_rng(3)
    out = []
    for k in range(4):
        r = rng.uniform(0.5, 8.0, 181)
        r[5], r[6], r[7], r[8] = np.inf, np.nan, 0.0, 30.0  # four kinds of no return
        out.append(
            LaserScan(
                ranges=r,
                angle_min=-np.pi / 2,
                angle_increment=np.pi / 360,
                range_min=0.1,
                range_max=8.0,
                stamp=100.0 + 0.1 * k,
                frame_id="laser_front",
                intensities=rng.uniform(0, 1000, 181) if k % 2 else None,
            )
        )
    return out


def _assert_same_scans(got: list[LaserScan], want: list[LaserScan]) -> None:
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g.ranges, w.ranges.astype(np.float32))
        np.testing.assert_array_equal(g.valid(), w.valid())
        assert g.valid()[5:9].tolist() == [False] * 4
        assert (g.angle_min, g.angle_increment) == pytest.approx((w.angle_min, w.angle_increment))
        assert (g.range_min, g.range_max) == pytest.approx((w.range_min, w.range_max))
        assert g.stamp == pytest.approx(w.stamp, abs=1e-9)
        assert g.frame_id == w.frame_id
        if w.intensities is None:
            assert g.intensities is None
        else:
            np.testing.assert_allclose(g.intensities, w.intensities, rtol=1e-6)


def test_write_scans_then_read_scans(tmp_path):
    want = _scans()
    path = bag.write_scans(tmp_path / "sim.bag", "/scan", want)
    assert bag.list_topics(path) == {"/scan": "sensor_msgs/msg/LaserScan"}
    _assert_same_scans(bag.read_scans(path, "/scan"), want)
    _assert_same_scans(bag.read_scans(path, "/scan", stamp="record"), want)


def test_write_scans_refuses_to_overwrite(tmp_path):
    path = bag.write_scans(tmp_path / "a.bag", "/scan", _scans()[:1])
    with pytest.raises(DataFileError, match="exists; pass overwrite=True"):
        bag.write_scans(path, "/scan", _scans())
    assert bag.message_count(path, "/scan") == 1
    bag.write_scans(path, "/scan", _scans(), overwrite=True)
    assert bag.message_count(path, "/scan") == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bag"]  # no temporary left behind


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_ros2_bag_folder_and_file(tmp_path, storage):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    Msg, Header, Time = (ts.types[t] for t in (bag.LASER_SCAN, "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    want = _scans()
    folder = tmp_path / "ros2bag"
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(folder, version=9, storage_plugin=plugin) as w:
        conn = w.add_connection("/front/scan", bag.LASER_SCAN, typestore=ts)
        for s in want:
            ns = int(round(s.stamp * 1e9))
            msg = Msg(
                header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=s.frame_id),
                angle_min=s.angle_min,
                angle_max=0.0,
                angle_increment=s.angle_increment,
                time_increment=0.0,
                scan_time=0.0,
                range_min=s.range_min,
                range_max=s.range_max,
                ranges=s.ranges.astype(np.float32),
                intensities=(s.intensities if s.intensities is not None else np.zeros(0)).astype(np.float32),
            )
            w.write(conn, ns, ts.serialize_cdr(msg, bag.LASER_SCAN))
    _assert_same_scans(bag.read_scans(folder, "/front/scan"), want)
    (storage_file,) = [p for p in folder.iterdir() if p.suffix in (".db3", ".mcap")]
    _assert_same_scans(bag.read_scans(storage_file, "/front/scan"), want)
    zpath = tmp_path / "ros2bag.zip"  # a zipped ROS 2 folder is found by its metadata.yaml
    with zipfile.ZipFile(zpath, "w") as zf:
        for f in folder.iterdir():
            zf.write(f, f"ros2bag/{f.name}")
    assert bag.open_bag_file(zpath).name == "ros2bag"
    assert bag.list_topics(zpath) == {"/front/scan": bag.LASER_SCAN}


def test_pointcloud2_round_trip_organized_and_flat(tmp_path):
    organized = np.arange(2 * 3 * 3, dtype=np.float64).reshape(2, 3, 3) / 4.0
    organized[0, 1] = np.nan
    flat = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 4.0]])
    path = bag.write_pointclouds(tmp_path / "pc.bag", "/cloud", [(5.0, organized), (5.5, flat)])
    (t0, c0), (t1, c1) = bag.read_pointclouds(path, "/cloud", organized=True)
    assert (t0, t1) == pytest.approx((5.0, 5.5))
    assert c0.points.shape == (2, 3, 3) and (c0.width, c0.height) == (3, 2)
    np.testing.assert_array_equal(c0.points, organized)
    np.testing.assert_array_equal(c1.points, flat)
    (_, d0), _ = bag.read_pointclouds(path, "/cloud")
    assert d0.points.shape == (5, 3)  # NaN point dropped when flattened
    np.testing.assert_array_equal(d0.points, np.delete(organized.reshape(-1, 3), 1, axis=0))
    (_, k0), _ = bag.read_pointclouds(path, "/cloud", keep_nan=True)
    assert k0.points.shape == (6, 3) and np.isnan(k0.points[1]).all()


# ------------------------------------------------------------------ errors


def test_missing_bag_file(tmp_path):
    with pytest.raises(DataFileError, match=r"nope\.bag: no such bag"):
        bag.read_scans(tmp_path / "nope.bag", "/scan")


def test_missing_topic_lists_the_topics(real_file):
    path = real_file(*LEG, "negative_2.bag")
    with pytest.raises(DataFileError) as err:
        bag.read_scans(path, "/scan")
    text = str(err.value)
    assert str(path) in text and "no topic '/scan'" in text
    for t in ("/left_scan", "/rear_scan", "/right_scan"):
        assert t in text
    with pytest.raises(DataFileError, match="/left_scan"):
        bag.message_count(path, "/scan")


def test_wrong_message_type_for_reader(real_file):
    path = real_file(*LEG, "positive_1_extracted.bag")
    with pytest.raises(DataFileError, match="holds geometry_msgs/msg/PoseArray messages; read_scans reads"):
        bag.read_scans(path, "/leg_cluster_positions")
    with pytest.raises(DataFileError, match="read_pose_arrays reads geometry_msgs/msg/PoseArray"):
        bag.read_pose_arrays(path, "/training_scan")
    with pytest.raises(DataFileError, match="read_person_tracks reads leg_tracker/Person"):
        bag.read_person_tracks(path, "/training_scan")
    with pytest.raises(DataFileError, match="read_pointclouds reads"):
        bag.read_pointclouds(path, "/training_scan")


@pytest.mark.parametrize("fraction", [0.02, 0.5, 0.999])
def test_truncated_bag(real_file, tmp_path, fraction):
    data = real_file(*LEG, "positive_1_extracted.bag").read_bytes()
    path = tmp_path / "truncated.bag"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(DataFileError, match=r"truncated\.bag: cannot open as a ROS bag, truncated or corrupt"):
        bag.read_scans(path, "/training_scan")


def test_corrupt_message_inside_bag(real_file, tmp_path):
    data = bytearray(real_file(*LEG, "positive_1_extracted.bag").read_bytes())
    mid = len(data) // 2
    data[mid : mid + 2000] = b"\xff" * 2000
    path = tmp_path / "corrupt.bag"
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"corrupt\.bag: .*cannot be decoded|corrupt\.bag: cannot"):
        bag.read_scans(path, "/training_scan")


def test_garbage_bytes(tmp_path):
    junk = tmp_path / "junk.bag"
    junk.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(DataFileError, match=r"junk\.bag: not a ROS bag"):
        bag.list_topics(junk)
    fake = tmp_path / "fake.bag"
    fake.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 8)
    with pytest.raises(DataFileError, match=r"fake\.bag: cannot open as a ROS bag"):
        bag.list_topics(fake)
    folder = tmp_path / "folder"
    folder.mkdir()
    with pytest.raises(DataFileError, match="not a ROS 2 bag"):
        bag.list_topics(folder)


def test_bad_zip(tmp_path):
    bad = tmp_path / "bad.bag.zip"
    bad.write_bytes(b"PK\x03\x04" + b"\x00" * 100)
    with pytest.raises(DataFileError, match=r"bad\.bag\.zip: not a readable zip"):
        bag.read_scans(bad, "/scan")
    empty = tmp_path / "empty.bag.zip"
    with zipfile.ZipFile(empty, "w") as zf:
        zf.writestr("readme.txt", "no bag here")
    with pytest.raises(DataFileError, match="holds no ROS bag"):
        bag.list_topics(empty)


def test_zipped_written_bag_round_trip(tmp_path):
    want = _scans()
    src = bag.write_scans(tmp_path / "w.bag", "/scan", want)
    zpath = tmp_path / "w.bag.zip"
    with zipfile.ZipFile(zpath, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.write(src, "w.bag")
    _assert_same_scans(bag.read_scans(zpath, "/scan"), want)
    # the same zip with its compressed bytes damaged: one clear error, nothing left in the cache
    data = bytearray(zpath.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = bytes(64)
    broken = tmp_path / "broken.bag.zip"
    broken.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"broken\.bag\.zip: not a readable zip file, truncated or corrupt"):
        bag.read_scans(broken, "/scan")
    assert not [p for p in (cache_dir() / "bags").iterdir() if p.name.startswith(("broken", ".broken"))]


def test_bad_arguments(tmp_path):
    path = bag.write_scans(tmp_path / "s.bag", "/scan", _scans())
    with pytest.raises(InputError, match="stamp must be"):
        bag.read_scans(path, "/scan", stamp="wall")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="dims must be 2 or 3"):
        bag.read_pose_arrays(path, "/scan", dims=4)
    with pytest.raises(InputError, match=r"must be named \*\.bag"):
        bag.write_scans(Path(tmp_path / "s.db3"), "/scan", _scans())


@pytest.mark.parametrize("bigendian", [False, True])
def test_pointcloud2_with_colour_label_and_padding(tmp_path, bigendian):
    # a PCL-style PointXYZRGBL cloud: 32-byte points (padding after xyz and after the label),
    # rows padded to 4 bytes more than width * point_step
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    Msg, Field = ts.types[bag.POINT_CLOUD2], ts.types["sensor_msgs/msg/PointField"]
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    h, w, step = 2, 3, 32
    e = ">" if bigendian else "<"
    rec = np.zeros(
        h * w,
        dtype=np.dtype(
            {
                "names": ["x", "y", "z", "rgb", "label"],
                "formats": [e + "f4"] * 4 + [e + "u4"],
                "offsets": [0, 4, 8, 16, 20],
                "itemsize": step,
            }
        ),
    )
    xyz = np.arange(h * w * 3, dtype=np.float32).reshape(-1, 3)
    rec["x"], rec["y"], rec["z"] = xyz.T
    rgb = np.array([0xFF0000, 0x00FF00, 0x0000FF, 0x808080, 0xFFFFFF, 0x000000], dtype=np.uint32)
    rec["rgb"] = rgb.view(np.float32).astype(e + "f4")
    rec["label"] = [0, 1, 2, 3, 4, 5]
    rows = rec.view(np.uint8).reshape(h, w * step)
    data = np.concatenate([rows, np.zeros((h, 4), dtype=np.uint8)], axis=1).reshape(-1)
    fields = [
        Field(name=n, offset=o, datatype=d, count=1)
        for n, o, d in (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("rgb", 16, 7), ("label", 20, 6))
    ]
    msg = Msg(
        header=Header(seq=0, stamp=Time(sec=7, nanosec=0), frame_id="cam"),
        height=h,
        width=w,
        fields=fields,
        is_bigendian=bigendian,
        point_step=step,
        row_step=w * step + 4,
        data=data,
        is_dense=True,
    )
    path = tmp_path / "rgbl.bag"
    with Writer(path) as wr:
        conn = wr.add_connection("/points", bag.POINT_CLOUD2, typestore=ts)
        wr.write(conn, 7 * 10**9, ts.serialize_ros1(msg, bag.POINT_CLOUD2))
    ((stamp, c),) = bag.read_pointclouds(path, "/points", organized=True)
    assert stamp == 7.0 and c.points.shape == (2, 3, 3)
    np.testing.assert_array_equal(c.points.reshape(-1, 3), xyz)
    np.testing.assert_array_equal(c.labels, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_array_equal(
        c.colors.reshape(-1, 3), [[1, 0, 0], [0, 1, 0], [0, 0, 1], [128 / 255] * 3, [1, 1, 1], [0, 0, 0]]
    )


def test_bag_defined_person_array_type(tmp_path):
    # a message type that exists only in the bag: leg_tracker/PersonArray of leg_tracker/Person
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg("geometry_msgs/Pose pose\nuint32 id\n", "leg_tracker/msg/Person"))
    ts.register(
        get_types_from_msg("std_msgs/Header header\nleg_tracker/Person[] people\n", "leg_tracker/msg/PersonArray")
    )
    Person, PersonArray = ts.types["leg_tracker/msg/Person"], ts.types["leg_tracker/msg/PersonArray"]
    Pose, Point, Quat = (ts.types[f"geometry_msgs/msg/{t}"] for t in ("Pose", "Point", "Quaternion"))
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]

    def person(pid: int, x: float, y: float):
        return Person(pose=Pose(position=Point(x=x, y=y, z=0.0), orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0)), id=pid)

    scans = _scans()[:2]
    scan_bag = bag.write_scans(tmp_path / "scans.bag", "/scan", scans)
    path = tmp_path / "people.bag"
    with Writer(path) as w:
        sc = w.add_connection("/scan", bag.LASER_SCAN, typestore=ts)
        pc = w.add_connection("/people", "leg_tracker/msg/PersonArray", typestore=ts)
        raw_scans = [raw for _, _, raw in _raw_messages(scan_bag)]
        for k, raw in enumerate(raw_scans):
            t = (100 + k) * 10**9
            w.write(sc, t, raw)
            people = [person(1, 1.0 + k, 2.0), person(7, -1.0, 0.5 * k)]
            msg = PersonArray(header=Header(seq=k, stamp=Time(sec=100 + k, nanosec=5), frame_id="laser"), people=people)
            w.write(pc, t + 1000, ts.serialize_ros1(msg, "leg_tracker/msg/PersonArray"))
    assert bag.list_topics(path)["/people"] == "leg_tracker/msg/PersonArray"
    tracks = bag.read_person_tracks(path, "/people")
    assert [(pid, xy.tolist()) for _, pid, xy in tracks] == [
        (1, [1.0, 2.0]),
        (7, [-1.0, 0.0]),
        (1, [2.0, 2.0]),
        (7, [-1.0, 0.5]),
    ]
    paired = bag.read_scans_with_tracks(path, "/scan", "/people")
    assert [[pid for pid, _ in people] for _, people in paired] == [[1, 7], [1, 7]]
    _assert_same_scans([s for s, _ in paired], scans)
    (_, first), _ = list(bag.read_messages(path, "/people"))
    assert first.header.seq == 0 and first.people[1].id == 7


def _raw_messages(path: Path):
    from rosbags.rosbag1 import Reader

    with Reader(path) as r:
        yield from r.messages()


@pytest.mark.parametrize("mode", ["message", "file"])
def test_a_zstd_bomb_in_a_compressed_ros2_bag_is_refused_and_honest_ones_read(tmp_path, mode):
    # rosbags unpacks a zstd message (message mode) or storage file (file mode, into a temporary
    # folder) whatever it holds; 80 MiB of zeros pack into a few kB, past lsn's 100x / 64 MiB bound
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    Msg, Header, Time = (ts.types[t] for t in (bag.LASER_SCAN, "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    want = _scans()

    def write(folder, bomb: bool):
        w = Writer(folder, version=9)
        w.set_compression(getattr(CompressionMode, mode.upper()), CompressionFormat.ZSTD)  # before opening
        with w:
            conn = w.add_connection("/scan", bag.LASER_SCAN, typestore=ts)
            for s in want:
                ns = int(round(s.stamp * 1e9))
                msg = Msg(header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=s.frame_id),
                          angle_min=s.angle_min, angle_max=0.0, angle_increment=s.angle_increment,
                          time_increment=0.0, scan_time=0.0, range_min=s.range_min, range_max=s.range_max,
                          ranges=s.ranges.astype(np.float32),
                          intensities=(s.intensities if s.intensities is not None else np.zeros(0)).astype(np.float32))
                w.write(conn, ns, ts.serialize_cdr(msg, bag.LASER_SCAN))
            if bomb:
                w.write(conn, 10**10, bytes(80 << 20))
        return folder

    honest = write(tmp_path / "honest", bomb=False)
    _assert_same_scans(bag.read_scans(honest, "/scan"), want)
    bomb = write(tmp_path / "bomb", bomb=True)
    assert sum(f.stat().st_size for f in bomb.iterdir()) < 2_000_000
    with pytest.raises(DataFileError, match="would unpack to more than"):
        bag.read_scans(bomb, "/scan")
