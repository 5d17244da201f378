"""The laser CLI commands, run through lsn.cli with the laser command module."""

from __future__ import annotations

import json

import pytest

import lsn.cli as cli
from lsn.errors import ModelFileError
from lsn.laser.detector import DEFAULT_MODEL, LaserLegDetector


def _main(monkeypatch, argv: list[str]) -> int:
    monkeypatch.setattr(cli, "COMMAND_MODULES", ("lsn.cli.laser",))
    return cli.main(argv)


def test_default_model_ships_and_says_what_it_was_trained_on():
    det = LaserLegDetector.load(DEFAULT_MODEL)
    info = det.training_info_
    assert info["positive_bags"] == [f"positive_{i}_extracted.bag" for i in (1, 2, 3, 4, 6, 7)]
    assert info["negative_bags"] == ["negative_2.bag"]
    assert info["made_by"] == "lsn train laser" and info["pipeline"] == "laser_default.toml"
    assert det.feature_names_ == det.config.features.names
    # trained for every scanner preset, real and decimated, and says so; the rear topic of the negative bag is
    # kept out of training (it measures false people)
    assert set(info["scanners"]) >= {"leg_tracker (real)", "leg_tracker (real, beams x2)", "leg_tracker (real, beams x3)",
                                     "sick_lms1xx (simulated)", "sick_tim (simulated)", "hokuyo_utm30lx (simulated)",
                                     "hokuyo_urg04lx (simulated)", "rplidar_a (simulated)"}
    assert info["negative_topics"] == {"negative_2.bag": ["/left_scan", "/right_scan"]}
    assert det.person_classifier_ is not None and det.config.segmentation.mode == "scaled"


@pytest.mark.real_data
def test_detect_json_lines_on_the_benchmark_bag(real_file, monkeypatch, capsys):
    bag = real_file("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
    assert _main(monkeypatch, ["detect", "laser", str(bag), "--topic", "/scan_base2", "--json"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 6179 + 991  # every scan of the bag, one line each
    rows = [json.loads(s) for s in lines]
    assert all(set(r) == {"frame_id", "stamp", "units", "people", "legs"} for r in rows)
    assert all(rows[i]["stamp"] <= rows[i + 1]["stamp"] for i in range(len(rows) - 1))
    with_people = [r for r in rows if r["people"]]
    assert len(with_people) > 0.5 * len(rows)  # someone is followed through most of the bag
    p = with_people[0]["people"][0]
    assert len(p["position"]) == 3 and p["position"] == p["floor_position"] and 0.0 <= p["score"] <= 1.0


@pytest.mark.real_data
@pytest.mark.slow
def test_train_then_bench_on_a_bag(real_file, monkeypatch, capsys, tmp_path):
    pos = real_file("laser", "leg_tracker", "positive_2_extracted.bag")
    neg = real_file("laser", "leg_tracker", "negative_2.bag")
    out = tmp_path / "m.npz"
    assert _main(monkeypatch, ["train", "laser", "--positive", str(pos), "--negative", str(neg), "--sim-scanners",
                               "--decimate", "1", "--pipeline", "pipelines/laser_adaboost.toml", "--out", str(out)]) == 0
    assert "adaboost" in capsys.readouterr().out
    det = LaserLegDetector.load(out)
    assert det.config.classifier.kind == "adaboost" and det.training_info_["legs"] > 90
    # refuses to overwrite, and a pipeline with other features than the model's
    assert _main(monkeypatch, ["train", "laser", "--positive", str(pos), "--negative", str(neg), "--out", str(out)]) == 1
    from lsn.cli.laser import _load_detector

    with pytest.raises(ModelFileError, match="features"):
        _load_detector(str(out), "pipelines/laser_paper.toml")
    with pytest.raises(ModelFileError, match="features"):  # the preset by its name
        _load_detector(str(out), "laser_paper")
    assert _main(monkeypatch, ["bench", "laser", str(pos), "--topic", "/training_scan", "--model", str(out),
                               "--repeat", "1", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["scans"] == 83 and res["beams"] == 768 and res["scans_per_s"] > 0
    assert res["scans_per_s_without_background"] > 0  # detect_batch alone; scans_per_s includes the static background
    assert set(res["ms_per_scan"]) == {"segmentation", "features", "classification", "pairing", "static_background",
                                       "end_to_end"}
    assert res["clusters_per_scan"] >= 1  # the labelled legs at least
    # what was timed: lsn detect laser's defaults (the model's config, batch 256, one thread, no floor)
    assert res["batch_size"] == 256 and res["floor"].startswith("none") and res["threads"].startswith("1")
    assert res["pipeline"].startswith("the model's own config")


def test_missing_bag_is_a_clear_error(monkeypatch, capsys, tmp_path):
    assert _main(monkeypatch, ["detect", "laser", str(tmp_path / "nope.bag")]) == 1
    assert "nope.bag" in capsys.readouterr().err


def test_every_laser_pipeline_loads_and_unknown_keys_are_refused(tmp_path):
    from pathlib import Path

    from lsn.config import load_toml
    from lsn.errors import ConfigError
    from lsn.laser.detector import LaserDetectorConfig

    files = sorted(Path(__file__).resolve().parents[2].joinpath("pipelines").glob("laser_*.toml"))
    assert {f.stem for f in files} >= {"laser_default", "laser_paper", "laser_adaboost", "laser_adaptive"}
    kinds = {f.stem: load_toml(LaserDetectorConfig, f).classifier.kind for f in files}
    assert kinds["laser_adaboost"] == "adaboost" and kinds["laser_paper"] == "random_forest"
    assert load_toml(LaserDetectorConfig, files[0]).segmentation.jump_distance > 0
    bad = tmp_path / "bad.toml"
    bad.write_text("[segmentation]\njump_distanse = 0.1\n")
    with pytest.raises(ConfigError, match="jump_distanse"):
        load_toml(LaserDetectorConfig, bad)
    # the shipped model was made with the default pipeline
    assert LaserLegDetector.load(DEFAULT_MODEL).config == load_toml(LaserDetectorConfig, files[[f.stem for f in files].index("laser_default")])


@pytest.mark.real_data
def test_detect_threshold_keeps_people_at_or_above_it(real_file, monkeypatch, capsys):
    bag = str(real_file("laser", "leg_tracker", "positive_2_extracted.bag"))

    def scores(*extra: str) -> list[float]:
        assert _main(monkeypatch, ["detect", "laser", bag, "--topic", "/training_scan", "--json", *extra]) == 0
        return [p["score"] for line in capsys.readouterr().out.splitlines() for p in json.loads(line)["people"]]

    default, half, low, high = scores(), scores("--threshold", "0.5"), scores("--threshold", "0.2"), scores(
        "--threshold", "0.8")
    # a still scanner (this bag's): 0.3 by default, where the static background drops the clutter; 0.5 (the shipped
    # model's) without the background
    assert min(default) >= 0.3 and min(scores("--keep-static")) >= 0.5
    assert min(half) >= 0.5 and min(low) >= 0.2 and min(high) >= 0.8
    assert len(high) < len(half) < len(default) < len(low)
    assert sorted(s for s in low if s >= 0.5) == sorted(half)  # the same people, only the cut moves
    assert _main(monkeypatch, ["detect", "laser", bag, "--topic", "/training_scan", "--threshold", "1.5"]) == 1
    assert "--threshold" in capsys.readouterr().err
