"""The tracking study end to end at its quick preset (one short sequence per sensor, 600 scans of the bag)."""

from __future__ import annotations

import math

import pytest

from lsn.studies.experiment import load, read_csv


@pytest.mark.slow
def test_quick_tracking_experiment(tmp_path, real_file):
    real_file("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
    module = load("tracking")
    assert module.main(["--quick", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"benchmark_bag.csv", "positive_bags.csv", "negative_bag.csv", "sim_sequences.csv", "sim_summary.csv",
            "speed.json", "config.json", "mota.png"} <= names
    pos = {(r["tracker"], r["bag"]): r for r in read_csv(tmp_path / "positive_bags.csv")}
    # --quick: the first two positive bags; the pooled row adds up the bags'
    for tracker in ("tracker (lsn track laser --static-sensor)", "tracker, people of person score >= 0.5 only"):
        parts = [r for (t, b), r in pos.items() if t == tracker and b != "all"]
        assert len(parts) == 2 and int(pos[(tracker, "all")]["truths"]) == sum(int(r["truths"]) for r in parts)
        assert 0.0 < float(pos[(tracker, "all")]["recall"]) <= 1.0
    # the people-free bag (its first 150 scans a topic): every track is false; the static map only takes tracks away,
    # and the tracker holds at most one false track in ten scans on any topic (one short-lived one on /rear_scan)
    neg = {(r["tracker"], r["topic"]): r for r in read_csv(tmp_path / "negative_bag.csv")}
    assert len(neg) == 6 and all(int(r["scans"]) == 150 for r in neg.values())
    for topic in ("/left_scan", "/right_scan", "/rear_scan"):
        moving = float(neg[("tracker (lsn track laser, no odometry)", topic)]["false_tracks_per_scan"])
        still = float(neg[("tracker, static map on", topic)]["false_tracks_per_scan"])
        assert still <= moving <= 0.1
    bag = {(r["tracker"], r["scored_in"]): r for r in read_csv(tmp_path / "benchmark_bag.csv")}
    tracked = bag[("tracker, static rule off (no odometry)", "annotated scans")]
    alone = bag[("detector alone", "annotated scans")]
    # on the first 600 scans tracking fills the detector's gaps (recall up by a tenth or more) without giving up
    # its precision, and reaches the bag figures: precision >= 0.9, MOTA >= 0.75 (the shipped person model
    # is precise on its own, precision 1.0 / recall 0.66 here, so the lift is in recall)
    assert float(tracked["recall"]) >= float(alone["recall"]) + 0.1
    assert float(tracked["precision"]) >= max(0.9, float(alone["precision"]) - 0.02)
    assert float(tracked["mota"]) >= 0.75
    rows = read_csv(tmp_path / "sim_sequences.csv")
    assert sorted(r["sensor"] for r in rows) == ["laser", "rgbd", "voxel"]
    assert all(math.isfinite(float(r["track_ms_per_frame"])) for r in rows)
    assert module.plot(tmp_path)[0].name == "mota.png"


@pytest.mark.slow
def test_quick_tracking_experiment_per_scanner(tmp_path):
    module = load("tracking")
    assert module.main(["--quick", "--scanners", "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"scanners.csv", "scanners_summary.csv"}
    summary = {r["scanner"]: r for r in read_csv(tmp_path / "scanners_summary.csv")}
    assert tuple(summary) == module.SCANNERS
    rows = read_csv(tmp_path / "scanners.csv")
    # the same room, paths and seed for every scanner; who counts (hit by >= 3 beams within 5 m) depends on it
    assert {r["seed"] for r in rows} == {"1"} and len(rows) == len(module.SCANNERS)
    for r in summary.values():
        assert int(r["truths"]) > 50 and 0.0 < float(r["mota"]) <= 1.0 and r["tracks_on_static_objects"] == "0"


def test_the_study_names_its_scanner():
    from lsn.errors import InputError
    from lsn.studies.tracking import TrackingStudyConfig

    assert TrackingStudyConfig().laser_scanner == "leg_tracker"
    with pytest.raises(InputError, match="unknown preset 'sonar'"):
        TrackingStudyConfig(laser_scanner="sonar")
