"""``lsn track laser`` on a small bag written here: a walker, a pole and a robot driving with odometry on /tf."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lsn.cli import main
from lsn.io import bag
from lsn.sim.analytic_laser import Scene2D, cast

RATE = 10.0
N = 40


def _robot(t: float) -> tuple[float, float, float]:
    return 0.3 * t, 0.0, 0.1 * t  # x, y, yaw: driving forward while turning slowly


def _walker(t: float) -> np.ndarray:
    return np.array([3.5, -2.0 + 1.0 * t])  # walking left at 1 m/s across the robot's view


def _scans() -> list:
    rng = np.random.default_rng(0)
    out = []
    for k in range(N):
        t = k / RATE
        x, y, yaw = _robot(t)
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s], [s, c]])
        p = _walker(t)
        swing = 0.15 * np.sin(2 * np.pi * 0.9 * t)
        legs = [p + [-0.1, swing], p + [0.1, -swing]]
        world = np.array([[*legs[0], 0.06], [*legs[1], 0.06], [2.5, 1.2, 0.04]])  # two legs and a pole
        local = world.copy()
        local[:, :2] = (world[:, :2] - [x, y]) @ R  # into the laser frame
        walls = np.array([[6.0, -6.0, 6.0, 6.0], [-6.0, 6.0, 6.0, 6.0], [-6.0, -6.0, 6.0, -6.0]])
        wl = walls.copy()
        wl[:, :2] = (walls[:, :2] - [x, y]) @ R
        wl[:, 2:] = (walls[:, 2:] - [x, y]) @ R
        scan, _ = cast(Scene2D(local, wl), noise=0.005, rng=rng, stamp=100.0 + t)
        out.append(scan)
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    from rosbags.rosbag1 import Reader, Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    folder = tmp_path_factory.mktemp("track")
    plain = bag.write_scans(folder / "plain.bag", "/scan", _scans())
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms\n", "tf2_msgs/msg/TFMessage"))
    TF, TS, Tr = (ts.types[f] for f in ("tf2_msgs/msg/TFMessage", "geometry_msgs/msg/TransformStamped",
                                        "geometry_msgs/msg/Transform"))
    V3, Q = ts.types["geometry_msgs/msg/Vector3"], ts.types["geometry_msgs/msg/Quaternion"]
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    with_tf = folder / "odom.bag"
    with Reader(plain) as r, Writer(with_tf) as w:
        sc = w.add_connection("/scan", bag.LASER_SCAN, typestore=ts)
        tc = w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=ts)
        for k in range(-2, N + 2):  # odometry at 20 Hz, a little longer than the scans
            for half in (0.0, 0.5):
                t = (k + half) / RATE
                x, y, yaw = _robot(t)
                ns = int(round((100.0 + t) * 1e9))
                msg = TF(transforms=[TS(
                    header=Header(seq=0, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="odom"),
                    child_frame_id="laser",
                    transform=Tr(translation=V3(x=x, y=y, z=0.3), rotation=Q(x=0.0, y=0.0, z=np.sin(yaw / 2),
                                                                               w=np.cos(yaw / 2))))])
                w.write(tc, ns, ts.serialize_ros1(msg, "tf2_msgs/msg/TFMessage"))
        for _, t_ns, raw in r.messages():
            w.write(sc, t_ns, raw)
    return plain, with_tf


def _lines(capsys) -> list[dict]:
    return [json.loads(x) for x in capsys.readouterr().out.splitlines()]


def test_track_laser_json_in_the_odometry_frame(bags, capsys, tmp_path):
    _, with_tf = bags
    out_bag = tmp_path / "tracks.bag"
    assert main(["track", "laser", str(with_tf), "--topic", "/scan", "--fixed-frame", "odom", "--json",
                 "--out-bag", str(out_bag)]) == 0
    lines = _lines(capsys)
    assert len(lines) == N
    assert all(set(x) == {"stamp", "frame_id", "tracks"} and x["frame_id"] == "laser" for x in lines)
    assert lines[0]["tracks"] == []
    last = lines[-1]
    assert [t["id"] for t in last["tracks"]] == [1]  # the walker; the pole never becomes a track
    assert sum(len(x["tracks"]) for x in lines) >= N - 15  # confirmed within about a second
    tr = last["tracks"][0]
    assert set(tr) == {"id", "position", "fixed_position", "velocity", "score", "age"}
    t = last["stamp"] - 100.0
    np.testing.assert_allclose(tr["fixed_position"], _walker(t), atol=0.2)
    np.testing.assert_allclose(tr["velocity"], [0.0, 1.0], atol=0.35)
    x, y, yaw = _robot(t)
    R = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    np.testing.assert_allclose(tr["position"], (np.array(tr["fixed_position"]) - [x, y]) @ R, atol=1e-3)
    # the copy holds everything plus one MarkerArray per scan
    topics = bag.list_topics(out_bag)
    assert topics == {"/scan": bag.LASER_SCAN, "/tf": "tf2_msgs/msg/TFMessage",
                      "/people_tracks": "visualization_msgs/msg/MarkerArray"}
    assert bag.message_count(out_bag, "/people_tracks") == N
    _, msg = list(bag.read_messages(out_bag, "/people_tracks"))[-1]
    assert msg.markers[0].action == 3 and msg.markers[1].header.frame_id == "odom" and msg.markers[1].id == 1


def test_track_laser_text_and_errors(bags, capsys, tmp_path):
    plain, _ = bags
    assert main(["track", "laser", str(plain), "--topic", "/scan"]) == 0
    text = capsys.readouterr().out.splitlines()
    assert len(text) == N and text[0].startswith("100.000  tracks 0")
    assert main(["track", "laser", str(plain), "--topic", "/scan", "--fixed-frame", "odom"]) == 1
    assert "no /tf or /tf_static topic" in capsys.readouterr().err
    gif = tmp_path / "t.gif"
    assert main(["track", "laser", str(plain), "--topic", "/scan", "--plot", str(gif), "--plot-frames", "5"]) == 0
    assert gif.stat().st_size > 1000
    assert main(["track", "laser", str(plain), "--topic", "/scan", "--plot", str(tmp_path / "t.png")]) == 1
    assert main(["track", "laser", str(plain), "--topic", "/scan", "--min-score", "1.5"]) == 1
    assert "--min-score must lie in [0, 1]" in capsys.readouterr().err


def test_tracking_file_changes_only_what_it_names_over_the_sensor_default(tmp_path):
    import argparse

    from lsn.cli.track import _tracking_config
    from lsn.tracking.people import PeopleTrackingConfig

    toml = tmp_path / "tracking.toml"
    toml.write_text("[tracker]\nconfirm_hits = 2\n")
    cfg = _tracking_config(argparse.Namespace(tracking=toml, no_static_map=False), "voxel")
    voxel = PeopleTrackingConfig.for_sensor("voxel")
    assert cfg.tracker.confirm_hits == 2
    assert cfg.tracker.min_travel == voxel.tracker.min_travel == 0.3 and cfg.static_map == voxel.static_map
    plain = _tracking_config(argparse.Namespace(tracking=None, no_static_map=True), "laser")
    assert plain == PeopleTrackingConfig(use_static_map=False)
