"""The rgbd commands end to end on a small written cloud: detect --json, train, bench, presets."""

import json
from pathlib import Path

import numpy as np
import pytest

import lsn.cli as cli
from lsn.background import StaticBackground
from lsn.config import load_toml
from lsn.io.cloud import read_cloud, write_cloud
from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.rgbd.floor import plane_of_pose
from lsn.sim.analytic_rgbd import AnalyticScene, Box, Camera, Cylinder, render

PIPELINES = sorted((Path(__file__).resolve().parents[2] / "pipelines").glob("rgbd_*.toml"))


@pytest.fixture()
def rgbd_cli(monkeypatch):
    monkeypatch.setattr(cli, "COMMAND_MODULES", ("lsn.cli.rgbd",))
    return cli.main


@pytest.fixture()
def scene_file(tmp_path):
    scene = AnalyticScene([Box((4.0, -1.5, 0.0), (4.6, -0.8, 0.75))],
                          [Cylinder(2.0, -0.5, person_id=0), Cylinder(2.6, 0.6, person_id=1)])
    cloud, _, pose = render(scene, Camera(scale=0.5, pitch_deg=10.0))
    path = tmp_path / "scene.pcd"
    write_cloud(path, cloud)
    return path, pose, scene


def test_detect_json_positions_in_the_file_frame(rgbd_cli, scene_file, analytic_detector, tmp_path, capsys):
    path, pose, scene = scene_file
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    plane = ",".join(f"{v:.9f}" for v in plane_of_pose(pose))
    assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), "--floor-plane", plane, "--json",
                     "--plot", str(tmp_path / "p.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["people"]) == 2
    z = sorted(p["position"][2] for p in out["people"])  # camera frame: z is depth, both in front
    assert 1.5 < z[0] < z[1] < 3.0
    assert set(out["people"][0]) == {"position", "floor_position", "box_min", "box_max", "height", "score", "n_clusters"}
    assert (out["frame_id"], out["stamp"], out["units"]) == ("scene.pcd", None, "m")
    assert all(abs(p["floor_position"][2] - 0.9) < 0.3 for p in out["people"])  # the cylinders' centres, ~0.9 m up
    assert (tmp_path / "p.png").stat().st_size > 10_000
    np.savetxt(tmp_path / "pose.txt", pose)
    assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), "--pose", str(tmp_path / "pose.txt"), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["people"]) == 2
    # a bad model file is a clear error (exit 1), not a traceback
    (tmp_path / "bad.npz").write_text("nope")
    assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(tmp_path / "bad.npz"), "--floor", "auto"]) == 1
    assert "model" in capsys.readouterr().err


def test_bench_on_a_file(rgbd_cli, scene_file, analytic_detector, tmp_path, capsys):
    path, pose, _ = scene_file
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    np.savetxt(tmp_path / "pose.txt", pose)
    assert rgbd_cli(["bench", "rgbd", str(path), "--model", str(model), "--pose", str(tmp_path / "pose.txt"),
                     "--repeat", "3", "--warmup", "1", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["n_people"] == 2 and res["median_ms"] > 0 and set(res["stages_ms"]) >= {"roi", "normals", "forest"}


@pytest.mark.parametrize("preset", PIPELINES, ids=[p.stem for p in PIPELINES])
def test_every_preset_loads_and_runs(preset, analytic_detector, analytic_frames, scene_file, tmp_path):
    config = load_toml(SurfaceNormalConfig, preset)
    same = config.features == analytic_detector.config.features
    if same and config.input.pixel_stride == analytic_detector.config.input.pixel_stride:
        analytic_detector.save(tmp_path / "m.npz")  # the same descriptor: the model loads into the preset
        det = SurfaceNormalDetector.load(tmp_path / "m.npz", config)
    else:  # another descriptor (the paper's) or pixel stride (the fast preset's): train for it
        det = SurfaceNormalDetector(config).fit(analytic_frames)
    path, pose, _ = scene_file
    from lsn.io.cloud import read_cloud

    people = det.detect(read_cloud(path, organized=True).points, pose=pose)
    assert len(people) == 2, preset.name


def test_train_refuses_to_replace_a_model_without_overwrite(rgbd_cli, tmp_path, capsys):
    out = tmp_path / "model.npz"
    out.write_bytes(b"the user's model")
    assert rgbd_cli(["train", "rgbd", "--out", str(out), "--no-progress"]) == 1
    assert "overwrite" in capsys.readouterr().err
    assert out.read_bytes() == b"the user's model"


def test_floor_plane_with_a_negative_first_coefficient_and_presets_by_name(rgbd_cli, scene_file, analytic_detector,
                                                                          tmp_path, capsys):
    path, pose, _ = scene_file
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    plane = plane_of_pose(pose)
    plane = -plane if plane[0] >= 0 else plane  # either sign is the same floor; the text starts with "-"
    text = ",".join(f"{v:.9f}" for v in plane)
    assert text.startswith("-")
    outs = []
    for form in (["--floor-plane", text], [f"--floor-plane={text}"]):
        assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), *form, "--json"]) == 0
        outs.append(json.loads(capsys.readouterr().out))
    assert len(outs[0]["people"]) == 2 and outs[0] == outs[1]
    # --pipeline takes a preset's name as well as its file
    by_name, by_path = [], []
    for spec, out in (("rgbd_default", by_name), (str(PIPELINES[0]), by_path)):
        assert PIPELINES[0].stem == "rgbd_default"
        assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), "--floor-plane", text,
                         "--pipeline", spec, "--json"]) == 0
        out.append(json.loads(capsys.readouterr().out))
    assert len(by_name[0]["people"]) == 2 and by_name == by_path
    assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), "--pipeline", "rgbd_nope"]) == 1
    assert "rgbd_default, rgbd_fast, rgbd_paper" in capsys.readouterr().err
    # a preset whose settings the model was not trained with: the error names the setting and the command for its model
    assert rgbd_cli(["detect", "rgbd", str(path), "--model", str(model), "--pipeline", "rgbd_fast"]) == 1
    err = capsys.readouterr().err
    assert "input.pixel_stride = 2 (the model: 1)" in err and "lsn train rgbd --pipeline rgbd_fast --out FILE" in err


def test_bench_defaults_are_those_of_detect(rgbd_cli, scene_file, analytic_detector, tmp_path, capsys):
    path, pose, _ = scene_file
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    assert rgbd_cli(["bench", "rgbd", str(path), "--model", str(model), "--repeat", "2", "--warmup", "0"]) == 0
    out = capsys.readouterr().out
    assert "floor: auto" in out and "threads: 2" in out  # lsn detect rgbd's defaults: automatic floor, 2 threads
    assert rgbd_cli(["bench", "rgbd", str(path), "--model", str(model), "--repeat", "2", "--warmup", "0",
                     "--floor-plane", ",".join(f"{v:.9f}" for v in plane_of_pose(pose)), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["floor"].startswith("given: plane") and res["threads"] == 2 and res["n_people"] == 2
    assert rgbd_cli(["bench", "rgbd", str(path), "--model", str(model), "--repeat", "2", "--warmup", "0",
                     "--floor", "once", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["floor"].startswith("estimated once") and res["n_people"] == 2
    assert rgbd_cli(["bench", "rgbd", str(path), "--model", str(model), "--floor", "known"]) == 1
    assert "--floor known" in capsys.readouterr().err


def test_detect_over_a_folder_and_a_bag_tracks_the_floor(rgbd_cli, scene_file, analytic_detector, tmp_path, capsys):
    from lsn.io.bag import write_pointclouds

    path, pose, _ = scene_file
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    cloud = read_cloud(path, organized=True).points
    wall, _, _ = render(AnalyticScene([Box((1.0, -4.0, 0.0), (1.2, 4.0, 3.0))]), Camera(scale=0.5, pitch_deg=10.0))
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, c in enumerate([cloud, cloud, wall, cloud]):  # the third frame sees a wall, no floor
        write_cloud(folder / f"frame_{k:03d}.pcd", c)
    assert rgbd_cli(["detect", "rgbd", str(folder), "--model", str(model), "--json"]) == 0
    lines = [json.loads(s) for s in capsys.readouterr().out.splitlines()]
    assert [d["frame_id"] for d in lines] == [f"frame_{k:03d}.pcd" for k in range(4)]  # one line per frame, in order
    assert [d["floor"]["status"] for d in lines] == ["fit", "checked", "kept", "checked"]
    assert all(d["floor"]["height"] == pytest.approx(pose[2, 3], abs=0.02) for d in lines)
    assert [len(d["people"]) for d in lines] == [2, 2, 0, 2] and all(d["stamp"] is None for d in lines)
    # a bag of PointCloud2, its stamps kept; the floor plane given: no "floor" key
    bag = write_pointclouds(tmp_path / "seq.bag", "/camera/depth/points", [(10.0, cloud), (10.1, cloud)])
    plane = ",".join(f"{v:.9f}" for v in plane_of_pose(pose))
    assert rgbd_cli(["detect", "rgbd", str(bag), "--model", str(model), "--json", "--floor-plane", plane]) == 0
    lines = [json.loads(s) for s in capsys.readouterr().out.splitlines()]
    assert [d["stamp"] for d in lines] == pytest.approx([10.0, 10.1]) and [len(d["people"]) for d in lines] == [2, 2]
    assert "floor" not in lines[0]
    # a sequence that starts without a floor skips those frames (said on stderr), then tracks it
    (folder / "frame_000.pcd").unlink()
    write_cloud(folder / "frame_000.pcd", wall)
    assert rgbd_cli(["detect", "rgbd", str(folder), "--model", str(model)]) == 0
    out = capsys.readouterr()
    assert "frame_000.pcd: skipped, no floor found yet" in out.err
    assert "frame_001.pcd: 2 people (floor fit" in out.out and "4 frames" not in out.out and "3 frames" in out.out
    assert rgbd_cli(["detect", "rgbd", str(folder), "--model", str(model), "--plot", str(tmp_path / "p.png")]) == 1
    assert "--plot draws one cloud" in capsys.readouterr().err


def test_bench_floor_reports_the_fit_over_seeds(rgbd_cli, scene_file, tmp_path, capsys):
    path, pose, _ = scene_file
    wall = tmp_path / "wall.npz"  # a wall straight ahead: no floor in any fit
    g = np.stack(np.meshgrid(np.linspace(-1, 1, 60), np.linspace(-1, 1, 60)), -1).reshape(-1, 2)
    write_cloud(wall, np.c_[g, np.full(len(g), 3.0)])
    assert rgbd_cli(["bench", "floor", str(path), str(wall), "--seeds", "3", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    scene, nothing = res["clouds"]
    assert scene["fits"] == 3 and scene["failed"] == 0
    assert scene["height_median"] == pytest.approx(pose[2, 3], abs=0.02) and scene["angle_max_deg"] < 0.5
    assert nothing["failed"] == 3 and "no floor" in nothing["first_failure"] and "height_median" not in nothing
    assert rgbd_cli(["bench", "floor", str(wall), "--seeds", "2"]) == 0
    assert "no floor in any of 2 fits" in capsys.readouterr().out


def test_detect_over_a_recording_looks_ahead_at_what_never_moves(rgbd_cli, analytic_frames, analytic_detector,
                                                                  tmp_path, capsys):
    # twelve frames of one still scene: its people (cylinders) never move, so to a fixed camera they are static
    # clutter. Reading the folder, the background first sees the first 10 frames: only those scoring >= keep_score
    # from frame 0 on; --no-lookahead judges each frame by the frames before it only, as a live camera's are:
    # everyone reported until the model has seen 10 frames
    frame = analytic_frames[0]
    model = tmp_path / "m.npz"
    analytic_detector.save(model)
    plain = analytic_detector.detect(frame.points, pose=frame.pose)
    high = sum(d.score >= StaticBackground().config.keep_score for d in plain)
    assert high < len(plain)
    folder = tmp_path / "still"
    folder.mkdir()
    for k in range(12):
        write_cloud(folder / f"frame_{k:03d}.pcd", frame.points)
    plane = ",".join(f"{v:.9f}" for v in plane_of_pose(frame.pose))
    counts = {}
    for flag in ([], ["--no-lookahead"]):
        assert rgbd_cli(["detect", "rgbd", str(folder), "--model", str(model), "--json", "--floor-plane", plane, *flag]) == 0
        counts[bool(flag)] = [len(json.loads(s)["people"]) for s in capsys.readouterr().out.splitlines()]
    assert counts[False] == [high] * 12
    assert counts[True][:9] == [len(plain)] * 9 and counts[True][9:] == [high] * 3
