"""``lsn simulate``: sequences written in the formats lsn.io reads, with a manifest of the ground truth."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from lsn.cli.sim import COMMANDS
from lsn.errors import ConfigError, InputError, OutputError
from lsn.io.bag import read_scans
from lsn.io.cloud import read_cloud
from lsn.sim.sequence import SequenceConfig, render_sequence, write_sequence


def simulate(*argv: str) -> int:
    (cmd,) = [c for c in COMMANDS if c.verb == "simulate"]
    assert cmd.target is None
    parser = argparse.ArgumentParser()
    cmd.add_arguments(parser)
    return cmd.run(parser.parse_args(list(argv)))


def test_simulate_rgbd_writes_clouds_labels_and_manifest(tmp_path):
    out = tmp_path / "seq"
    assert simulate("--out", str(out), "--frames", "2", "--people", "2", "--seed", "3") == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 3 and manifest["sensor"] == "rgbd" and len(manifest["frames"]) == 2
    assert manifest["config"]["camera"]["intrinsics"]["fx"] == 525.0
    f1 = manifest["frames"][1]
    assert f1["stamp"] == pytest.approx(0.1)
    assert [p["person_id"] for p in f1["people"]] == [0, 1]
    assert all(0.0 <= p["visible_fraction"][0] <= 1.0 for p in f1["people"])
    cloud = read_cloud(out / f1["cloud"], organized=True)
    assert cloud.points.shape == (480, 640, 3)
    labels = np.load(out / f1["labels"])
    np.testing.assert_array_equal(cloud.labels, labels["person_id"])
    assert np.isnan(cloud.points[labels["object_class"] == -1]).all()
    assert f1["n_points"] == int(np.isfinite(cloud.points[..., 2]).sum())
    seen = {p["person_id"] for p in f1["people"] if p["visible_fraction"][0] > 0.05}
    assert seen <= set(np.unique(cloud.labels).tolist())
    # written into a non-empty folder only on request: an OutputError (an LsnError: one line, status 1),
    # from the command's check before simulating and from write_sequence itself
    with pytest.raises(OutputError, match="not empty"):
        simulate("--out", str(out), "--frames", "1")
    with pytest.raises(OutputError, match="not empty"):
        write_sequence(SequenceConfig(n_frames=1), out)
    assert simulate("--out", str(out), "--frames", "1", "--overwrite") == 0


def test_simulate_laser_writes_a_bag(tmp_path):
    out = tmp_path / "laser"
    assert simulate("--out", str(out), "--sensor", "laser", "--frames", "3", "--scene", "corridor") == 0

    def strict(constant):
        raise ValueError(f"manifest.json is not strict JSON: {constant}")

    # The LMS200's no-return range is inf; the manifest stays readable by strict JSON parsers.
    manifest = json.loads((out / "manifest.json").read_text(), parse_constant=strict)
    assert manifest["config"]["laser"]["no_return_value"] is None
    scans = read_scans(out / manifest["files"]["scans"], manifest["files"]["topic"])
    assert len(scans) == 3 and scans[0].n_beams == 361
    assert [s.stamp for s in scans] == pytest.approx([0.0, 0.1, 0.2])
    labels = np.load(out / manifest["files"]["labels"])
    assert labels["person_id"].shape == (3, 361)
    valid = np.stack([s.valid() for s in scans])
    assert (labels["object_class"][~valid] == -1).all()
    assert (labels["object_class"][valid & ~labels["mixed"]] >= 0).all()


def test_multi_sequence_frames_and_moving_people():
    cfg = SequenceConfig(sensor="multi", n_frames=2, n_people=2, n_wall_sensors=2, seed=5)
    frames = list(render_sequence(cfg))
    assert len(frames) == 2 and all(len(f.frames) == 2 for f in frames)
    p0, p1 = frames[0].people[0].position, frames[1].people[0].position
    assert 0.05 < np.linalg.norm(p1 - p0) < 0.2  # 1.0-1.6 m/s over 0.1 s
    again = list(render_sequence(cfg))
    np.testing.assert_array_equal(frames[1].frames[0].points, again[1].frames[0].points)


def test_static_people_and_a_moving_sensor():
    cfg = SequenceConfig(sensor="laser", n_frames=3, n_people=2, motion="static", sensor_speed=0.5, seed=2)
    frames = list(render_sequence(cfg))
    np.testing.assert_allclose(frames[1].people[0].position, frames[0].people[0].position)
    step = np.linalg.norm(frames[2].pose[:2, 3] - frames[0].pose[:2, 3])
    assert abs(step - 0.5 * 0.2) < 1e-9
    assert frames[0].pose[2, 3] == 0.30


def test_bad_sequence_settings_are_refused(tmp_path):
    with pytest.raises(InputError, match="scene"):
        SequenceConfig(scene="moon")
    with pytest.raises(InputError, match="n_frames"):
        SequenceConfig(n_frames=0)
    bad = tmp_path / "bad.toml"
    bad.write_text("n_frames = 2\nspeed = 3\n")
    with pytest.raises(ConfigError, match="speed"):
        simulate("--out", str(tmp_path / "x"), "--config", str(bad))


def test_a_config_file_sets_the_sensor_model(tmp_path):
    good = tmp_path / "seq.toml"
    good.write_text("n_frames = 1\nn_people = 1\n[camera]\nrange_max = 6.0\ninvalid_border = [0, 0, 0, 0]\n"
                    "colors = false\n[camera.intrinsics]\nwidth = 320\nheight = 240\ncx = 159.5\ncy = 119.5\n"
                    "fx = 262.5\nfy = 262.5\n")
    out = tmp_path / "small"
    assert simulate("--out", str(out), "--config", str(good), "--format", "npz") == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["camera"]["range_max"] == 6.0 and manifest["config"]["n_frames"] == 1
    cloud = read_cloud(out / manifest["frames"][0]["cloud"], organized=True)
    assert cloud.points.shape == (240, 320, 3) and np.nanmax(cloud.points[..., 2]) <= 6.0


def test_the_package_exports_resolve_lazily():
    import lsn.sim as sim

    assert {"KINECT_V1", "SICK_LMS200"} <= set(sim.__all__)
    for name in sim.__all__:
        assert getattr(sim, name) is not None
    assert sim.KINECT_V1.intrinsics.fx == 525.0 and sim.SICK_LMS200.n_beams == 361
    with pytest.raises(AttributeError):
        sim.no_such_name  # noqa: B018


def test_the_commands_plug_into_the_lsn_cli(monkeypatch):
    import lsn.cli

    monkeypatch.setattr(lsn.cli, "COMMAND_MODULES", ("lsn.cli.sim",))
    parser = lsn.cli.build_parser()
    args = parser.parse_args(["simulate", "--out", "x", "--sensor", "laser", "--frames", "4"])
    assert args.sensor == "laser" and args.frames == 4
    bench = parser.parse_args(["bench", "sim", "--repeat", "3"])
    assert bench.repeat == 3 and bench._run is [c for c in COMMANDS if c.verb == "bench"][0].run
