"""The detector end to end on ray-cast multi-Kinect frames, with the shipped model; its CLI; the sequence file."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from lsn.cli.voxel import COMMANDS
from lsn.errors import DataFileError, ModelFileError, NotFittedError
from lsn.io.sequence import DepthSequence, load_sequence, save_sequence
from lsn.sim.analytic_voxel import Box, SyntheticPerson, ceiling_sensors, render_frame
from lsn.voxel.detector import DEFAULT_MODEL, VoxelCnnDetector, VoxelDetectorConfig

pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there
HALF_RES = (256, 212, 70.6, 60.0)  # a Kinect v2 at half resolution: 4x faster to ray cast, still ~3 cm pixels at 5 m


def _cli(argv: list[str], capsys) -> str:
    verb, target, *rest = argv
    cmd = next(c for c in COMMANDS if c.verb == verb and c.target == target)
    p = argparse.ArgumentParser()
    cmd.add_arguments(p)
    assert cmd.run(p.parse_args(rest)) == 0
    return capsys.readouterr().out


@pytest.fixture(scope="module")
def detector() -> VoxelCnnDetector:
    return VoxelCnnDetector.default()


@pytest.fixture(scope="module")
def frame():
    people = [SyntheticPerson(0, 3.5, 5.0, 1.80), SyntheticPerson(1, 6.2, 4.2, 1.62), SyntheticPerson(2, 5.0, 6.8, 1.72)]
    structures = [Box((7.6, 7.0, 0.0), (8.8, 8.2, 1.2)), Box((1.5, 1.5, 0.0), (2.1, 2.1, 0.3))]  # a machine, a crate
    poses = ceiling_sensors()
    clouds, _ = render_frame(people, poses, np.random.default_rng(11), structures=structures, camera=HALF_RES)
    return people, clouds, poses


def test_finds_the_people_and_not_the_structures(detector, frame):
    people, clouds, poses = frame
    res = detector.analyse(clouds, poses)
    found = res.detections
    assert len(found) == 3
    for p in people:
        d = min(found, key=lambda d: np.hypot(d.position[0] - p.x, d.position[1] - p.y))
        assert np.hypot(d.position[0] - p.x, d.position[1] - p.y) < 0.06
        assert abs(d.height - p.height) <= 0.06  # the top of the box is the measured height
        assert d.box_min[2] <= 0.2 and min(d.scores) >= 0.5
    # The machine (1.2 m block) is a candidate cluster and is rejected by the classifier.
    assert len(res.candidates) >= 4
    assert set(res.seconds) == {"merge", "cluster", "flatten", "classify"}


def test_either_view_rule_finds_at_least_as_many(detector, frame):
    _, clouds, poses = frame
    both = detector.detect(clouds, poses)
    either = VoxelCnnDetector.from_classifier(detector.classifier_, VoxelDetectorConfig(require_both_views=False)).detect(clouds, poses)
    assert len(both) == 3 and len(either) >= len(both)


def test_save_load_keeps_config_and_outputs(detector, frame, tmp_path):
    _, clouds, poses = frame
    cfg = VoxelDetectorConfig(threshold=0.7)
    det = VoxelCnnDetector.from_classifier(detector.classifier_, cfg)
    det.save(tmp_path / "d")
    back = VoxelCnnDetector.load(tmp_path / "d")
    assert back.config == cfg
    a = [d.to_json() for d in det.detect(clouds, poses)]
    b = [d.to_json() for d in back.detect(clouds, poses)]
    assert len(a) == 3 and a == b


def test_unfitted_and_bad_files():
    with pytest.raises(NotFittedError):
        VoxelCnnDetector().detect([np.zeros((1, 3))], [np.eye(4)])
    with pytest.raises(ModelFileError):
        VoxelCnnDetector.load(DEFAULT_MODEL.parent / "no_such_model.npz")


def test_detect_command_on_a_recorded_sequence(frame, tmp_path, capsys):
    people, clouds, poses = frame
    seq = DepthSequence(np.stack(poses), np.stack(clouds)[None].astype(np.float32))
    path = save_sequence(tmp_path / "seq.npz", seq)
    assert load_sequence(path).clouds.shape == (1, 6, 212, 256, 3)
    out = [json.loads(line) for line in _cli(["detect", "voxel", str(path), "--json"], capsys).splitlines()]
    assert len(out) == 1 and len(out[0]["people"]) == 3 and out[0]["frame_id"] == "seq.npz"
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(DataFileError):
        load_sequence(tmp_path / "bad.npz")


def test_bench_command_reports_every_stage(capsys):
    res = json.loads(_cli(["bench", "voxel", "--frames", "1", "--repeats", "1", "--sensors", "2", "--json"], capsys))
    assert set(res["ms_per_stage"]) == {"merge", "cluster", "flatten", "classify", "total"}
    assert set(res["cpu_ms_per_stage"]) == set(res["ms_per_stage"])
    assert res["cpu_ms_per_stage"]["merge"] > 0 and res["cpu_ms_per_stage"]["total"] == res["cpu_ms_per_frame"]
    assert res["frames_per_second"] > 0 and res["sensors"] == 2 and res["points_per_frame"] > 100_000
    assert res["max_rss_mb"] > 0
    assert res["command"] == "lsn bench voxel --frames 1 --repeats 1 --sensors 2"
    # the defaults of `lsn detect voxel`: the sensors' given poses, one torch thread in the classify stage
    assert res["floor"].startswith("given") and res["threads"].startswith("1 torch thread")


def test_classify_stage_runs_on_one_torch_thread_and_restores_the_callers(detector, frame, monkeypatch):
    torch = pytest.importorskip("torch")
    _, clouds, poses = frame
    assert VoxelDetectorConfig().threads == 1
    seen = []
    predict = detector.classifier_.predict_proba
    monkeypatch.setattr(detector.classifier_, "predict_proba", lambda images: seen.append(torch.get_num_threads())
                        or predict(images))
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        assert len(detector.detect(clouds, poses)) == 3
        assert seen == [1] and torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_detect_command_reads_the_folder_of_lsn_simulate(detector, tmp_path, capsys):
    from lsn.cli import main

    out_dir = tmp_path / "multi"
    assert main(["simulate", "--sensor", "multi", "--frames", "1", "--seed", "0", "--out", str(out_dir)]) == 0
    capsys.readouterr()
    seq = load_sequence(out_dir)  # manifest.json + one organised cloud per frame and wall sensor
    manifest = json.loads((out_dir / "manifest.json").read_text())
    assert seq.n_frames == 1 and seq.clouds.shape[:2] == (1, len(manifest["frames"][0]["sensors"]))
    truth = seq.truth[0][np.isfinite(seq.truth[0][:, 0])]
    assert len(truth) == len(manifest["frames"][0]["people"]) == 3
    assert set(np.unique(seq.person_ids)) >= {-1, *truth[:, 3].astype(int)}
    found = detector.detect(seq.frame(0), list(seq.poses))
    # seed 0: three people in the office, two of them side by side (one cluster); every detection is a true person
    assert len(found) >= 2
    for d in found:
        assert np.min(np.hypot(truth[:, 0] - d.position[0], truth[:, 1] - d.position[1])) < 0.5
    lines = _cli(["detect", "voxel", str(out_dir)], capsys).splitlines()
    assert lines[0].startswith(f"frame 0: {len(found)} people") and len(lines) == 1
    (tmp_path / "rgbd").mkdir()
    (tmp_path / "rgbd" / "manifest.json").write_text(json.dumps({"sensor": "rgbd", "frames": []}))
    with pytest.raises(DataFileError, match="--sensor multi"):
        load_sequence(tmp_path / "rgbd")
    with pytest.raises(DataFileError, match="manifest"):
        load_sequence(tmp_path)


def test_background_removal_separates_a_person_touching_a_machine(detector):
    machine = [Box((7.42, 7.0, 0.0), (8.8, 8.2, 1.2))]
    person = [SyntheticPerson(0, 7.25, 7.6, 1.75)]
    poses = ceiling_sensors()
    rng = np.random.default_rng(4)
    empty, _ = render_frame([], poses, rng, structures=machine, camera=HALF_RES)
    busy, _ = render_frame(person, poses, rng, structures=machine, camera=HALF_RES)
    plain = detector.analyse(busy, poses)
    # The person and the machine are one cluster, 1.75 m high and about 1.6 m wide: a candidate, but not Human.
    near = [d for d in plain.detections if np.hypot(d.position[0] - 7.25, d.position[1] - 7.6) < 0.1]
    assert near == []
    det = VoxelCnnDetector.from_classifier(detector.classifier_, detector.config).fit_background([(empty, poses)])
    found = det.detect(busy, poses)
    assert len(found) == 1
    # Measured 0.081 m: the grown background also takes the person's voxels next to the machine.
    assert np.hypot(found[0].position[0] - 7.25, found[0].position[1] - 7.6) < 0.1
    assert det.detect(empty, poses) == []


def test_detect_command_simulates_with_lsn_sim(capsys, monkeypatch):
    # --simulate renders lsn.sim's furnished lab with six ceiling Kinect v2; seed 0, 3 frames: 9 people,
    # every detection is one of them (within 0.5 m) and most of them are found.
    import lsn.sim.multi

    made = []  # the sequence the command simulates, for its truth (the JSON frames hold detections only)
    simulate = lsn.sim.multi.simulate_sequence
    monkeypatch.setattr(lsn.sim.multi, "simulate_sequence", lambda *a, **k: made.append(simulate(*a, **k)) or made[0])
    out = [json.loads(line) for line in _cli(["detect", "voxel", "--simulate", "3", "--json"], capsys).splitlines()]
    assert len(out) == 3 and len(made) == 1
    found, n_true = 0, 0
    for k, rec in enumerate(out):
        assert rec["frame_id"] == "simulated" and rec["stamp"] is None
        truth = made[0].truth[k][np.isfinite(made[0].truth[k][:, 0]), :2]
        n_true += len(truth)
        for d in rec["people"]:
            assert d["position"] == d["floor_position"]
            assert np.min(np.linalg.norm(truth - np.array(d["position"][:2]), axis=1)) < 0.5
            found += 1
    assert n_true == 9 and found >= 5
