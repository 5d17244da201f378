"""The three ``lsn detect ... --json`` commands write one schema (README "Output schema", lsn.io.detections)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import lsn.cli as cli
from lsn.errors import InputError
from lsn.io.detections import frame_json, person_json

# The keys each detector adds to a person, and to a frame.
PERSON_EXTRAS = {
    "rgbd": {"box_min", "box_max", "height", "n_clusters"},
    "laser": {"legs"},
    "voxel": {"box_min", "box_max", "height", "scores", "n_voxels"},
}
FRAME_EXTRAS = {"rgbd": set(), "laser": {"legs"}, "voxel": set()}


def _is_point(v) -> bool:
    return isinstance(v, list) and len(v) == 3 and all(isinstance(x, float) and math.isfinite(x) for x in v)


def check_frame(frame: dict, detector: str) -> None:
    """Assert that ``frame`` (one parsed --json line) follows the common schema with ``detector``'s extras."""
    assert set(frame) == {"frame_id", "stamp", "units", "people"} | FRAME_EXTRAS[detector]
    assert list(frame)[:4] == ["frame_id", "stamp", "units", "people"]
    assert isinstance(frame["frame_id"], str) and frame["frame_id"]
    assert frame["stamp"] is None or isinstance(frame["stamp"], float)
    assert frame["units"] == "m"
    for p in frame["people"]:
        assert set(p) == {"position", "floor_position", "score"} | PERSON_EXTRAS[detector]
        assert _is_point(p["position"]) and _is_point(p["floor_position"])
        assert isinstance(p["score"], float) and 0.0 <= p["score"] <= 1.0
        if "box_min" in p:
            assert _is_point(p["box_min"]) and _is_point(p["box_max"])
            assert all(a <= b for a, b in zip(p["box_min"], p["box_max"]))
            assert isinstance(p["height"], float)
    if detector == "laser":
        for leg in frame["legs"]:
            assert set(leg) == {"position", "score"} and _is_point(leg["position"]) and 0.0 <= leg["score"] <= 1.0
        for p in frame["people"]:
            assert 1 <= len(p["legs"]) <= 2 and all(0 <= i < len(frame["legs"]) for i in p["legs"])


def _lines(monkeypatch, capsys, module: str, argv: list[str]) -> list[dict]:
    monkeypatch.setattr(cli, "COMMAND_MODULES", (module,))
    assert cli.main(argv) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


@pytest.mark.real_data
def test_rgbd_on_the_shared_office_cloud(real_file, monkeypatch, capsys):
    path = real_file("rgbd", "pcl", "office1.pcd")
    (frame,) = _lines(monkeypatch, capsys, "lsn.cli.rgbd", ["detect", "rgbd", str(path), "--floor", "auto", "--json"])
    check_frame(frame, "rgbd")
    assert frame["frame_id"] == "office1.pcd" and frame["stamp"] is None
    assert frame["people"] == []  # the shared office cloud holds nobody (tests/rgbd/test_rgbd_real.py)


def test_rgbd_people_of_a_simulated_office(monkeypatch, capsys, tmp_path):
    from lsn.cli.bench_rgbd import simulated_frame
    from lsn.io.cloud import write_cloud

    frame, _ = simulated_frame()  # a 640x480 Kinect v1 office with three people
    write_cloud(tmp_path / "office.pcd", frame.points)
    np.savetxt(tmp_path / "pose.txt", frame.pose)
    (out,) = _lines(monkeypatch, capsys, "lsn.cli.rgbd",
                    ["detect", "rgbd", str(tmp_path / "office.pcd"), "--pose", str(tmp_path / "pose.txt"), "--json"])
    check_frame(out, "rgbd")
    assert len(out["people"]) == 3  # standing, walking, sitting
    for p in out["people"]:
        # floor_position is position taken through the sensor-to-floor pose; the floor is z = 0
        moved = frame.pose[:3, :3] @ np.array(p["position"]) + frame.pose[:3, 3]
        np.testing.assert_allclose(p["floor_position"], moved, atol=2e-4)
        assert 0.3 < p["floor_position"][2] < p["height"]


def test_laser_on_a_bag_of_synthetic_scans(monkeypatch, capsys, tmp_path):
    from lsn.io.bag import write_scans
    from lsn.sim.analytic_laser import Scene2D, cast

    legs = [[2.0, -0.1, 0.06], [2.0, 0.1, 0.06], [3.0, 1.0, 0.06], [3.0, 1.2, 0.06]]
    walls = [[6, -6, 6, 6], [-6, 6, 6, 6], [-6, -6, 6, -6]]
    rng = np.random.default_rng(0)
    scans = [cast(Scene2D(np.array(legs), np.array(walls, float)), noise=0.005, rng=rng, stamp=10.0 + k)[0]
             for k in range(3)]
    bag = write_scans(tmp_path / "scans.bag", "/scan", scans)
    frames = _lines(monkeypatch, capsys, "lsn.cli.laser", ["detect", "laser", str(bag), "--topic", "/scan", "--json"])
    assert [f["stamp"] for f in frames] == [10.0, 11.0, 12.0]
    for f in frames:
        check_frame(f, "laser")
        assert f["frame_id"] == "laser"  # the scans' header frame_id
        assert len(f["people"]) >= 1
        for p in f["people"]:
            assert p["position"] == p["floor_position"] and p["position"][2] == 0.0
        for p in f["people"]:  # each one of the two people, at (2, 0) and (3, 1.1)
            assert min(np.hypot(p["position"][0] - x, p["position"][1] - y) for x, y in ((2.0, 0.0), (3.0, 1.1))) < 0.2


def test_voxel_on_a_recorded_sequence(monkeypatch, capsys, tmp_path):
    pytest.importorskip("torch")
    from lsn.io.sequence import DepthSequence, save_sequence
    from lsn.sim.analytic_voxel import SyntheticPerson, ceiling_sensors, render_frame

    people = [SyntheticPerson(0, 3.5, 5.0, 1.80), SyntheticPerson(1, 6.2, 4.2, 1.62)]
    poses = ceiling_sensors()
    clouds, _ = render_frame(people, poses, np.random.default_rng(11), camera=(256, 212, 70.6, 60.0))
    path = save_sequence(tmp_path / "seq.npz", DepthSequence(np.stack(poses), np.stack(clouds)[None].astype(np.float32)))
    (frame,) = _lines(monkeypatch, capsys, "lsn.cli.voxel", ["detect", "voxel", str(path), "--json"])
    check_frame(frame, "voxel")
    assert frame["frame_id"] == "seq.npz" and frame["stamp"] is None
    assert len(frame["people"]) == 2
    for p in frame["people"]:
        assert p["position"] == p["floor_position"]  # the voxel detector works in the floor frame
        assert min(np.hypot(p["position"][0] - q.x, p["position"][1] - q.y) for q in people) < 0.1


def test_the_frame_builders_keep_the_common_keys():
    person = person_json([1, 2, 3], [3, -1, 0.5], 0.5, height=1.7)
    assert person == {"position": [1.0, 2.0, 3.0], "floor_position": [3.0, -1.0, 0.5], "score": 0.5, "height": 1.7}
    frame = frame_json("cam", 2, [person])
    assert frame == {"frame_id": "cam", "stamp": 2.0, "units": "m", "people": [person]}
    with pytest.raises(InputError, match=r"\[0, 1\]"):
        person_json([0, 0, 0], [0, 0, 0], 1.5)
    with pytest.raises(InputError, match="3 coordinates"):
        person_json([0, 0], [0, 0, 0], 0.5)
    with pytest.raises(InputError, match="common keys"):
        frame_json("cam", None, [], units="mm")
