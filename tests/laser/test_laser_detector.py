"""The detector end to end: synthetic scenes with a known answer, and the real leg_tracker bags split by bag."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError, ModelFileError, NotFittedError
from lsn.eval.metrics import pr_curve
from lsn.laser.classifiers import ClassifierConfig
from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector, scan_features
from lsn.laser.features import FeatureConfig
from lsn.laser.people import PairingConfig
from lsn.laser.segmentation import PAPER_SEGMENTATION
from lsn.scan import LaserScan
from lsn.sim.analytic_laser import Scene2D, cast


def _scene(rng: np.random.Generator, n_people: int) -> tuple[Scene2D, np.ndarray]:
    """A room (walls, a few boxes and thick posts) with people standing as two leg circles."""
    people = np.column_stack([rng.uniform(1.0, 4.0, n_people), rng.uniform(-2.0, 2.0, n_people)])
    circles = []
    for p in people:
        yaw = rng.uniform(0, np.pi)
        off = 0.1 * np.array([np.cos(yaw), np.sin(yaw)])
        for s in (-1, 1):
            circles.append([*(p + s * off), rng.uniform(0.05, 0.07)])
    for _ in range(3):  # posts thicker than legs
        circles.append([rng.uniform(1.0, 5.0), rng.uniform(-3.0, 3.0), rng.uniform(0.15, 0.3)])
    segs = [[6, -6, 6, 6], [-6, 6, 6, 6], [-6, -6, 6, -6]]
    for _ in range(3):  # boxes: two sides each
        c = np.array([rng.uniform(1.5, 5.0), rng.uniform(-4, 4)])
        w = rng.uniform(0.3, 0.8)
        segs += [[c[0] - w, c[1] - w, c[0] - w, c[1] + w], [c[0] - w, c[1] - w, c[0] + w, c[1] - w]]
    return Scene2D(np.array(circles), np.array(segs, dtype=float)), people


def _training(rng: np.random.Generator, n: int, cfg: LaserDetectorConfig) -> tuple[np.ndarray, np.ndarray]:
    Xs, ys = [], []
    for _ in range(n):
        scene, _ = _scene(rng, 2)
        scan, hit = cast(scene, noise=0.01, rng=rng)
        seg, X = scan_features([scan], cfg.segmentation, cfg.features)
        n_leg_circles = 4
        y = np.array([np.all((hit[seg.beam[a:a + c]] >= 0) & (hit[seg.beam[a:a + c]] < n_leg_circles))
                      for a, c in zip(seg.start, seg.count)], dtype=int)
        Xs.append(X)
        ys.append(y)
    return np.vstack(Xs), np.concatenate(ys)


@pytest.fixture(scope="module")
def detector() -> LaserLegDetector:
    cfg = LaserDetectorConfig(classifier=ClassifierConfig(n_estimators=20))
    X, y = _training(np.random.default_rng(0), 60, cfg)
    return LaserLegDetector(cfg).fit(X, y, training_info={"source": "synthetic test scenes"})


def test_detects_people_in_new_synthetic_scenes(detector):
    rng = np.random.default_rng(1)
    found, total, false = 0, 0, 0
    for _ in range(20):
        scene, people = _scene(rng, 2)
        scan, hit = cast(scene, noise=0.01, rng=rng)
        # people with a leg hit by at least 3 beams can be found; the others are hidden
        seen = np.array([max(np.sum(hit == 2 * k), np.sum(hit == 2 * k + 1)) >= 3 for k in range(len(people))])
        people = people[seen]
        det = detector.detect(scan)
        if len(people) == 0:
            continue
        d = np.hypot(det.people.positions[:, None, 0] - people[None, :, 0], det.people.positions[:, None, 1] - people[None, :, 1])
        found += int(np.sum(d.min(axis=0) < 0.3)) if len(det.people) else 0
        false += int(np.sum(d.min(axis=1) > 0.5)) if len(det.people) else 0
        total += len(people)
    assert found / total > 0.8, found / total
    assert false <= 10, false  # at most one false person every two scans


def test_batch_equals_single_and_json(detector):
    rng = np.random.default_rng(2)
    scans = [cast(_scene(rng, 1)[0], noise=0.01, rng=rng, stamp=float(i))[0] for i in range(5)]
    batch = detector.detect_batch(scans)
    assert len(batch) == 5 and [b.stamp for b in batch] == [0.0, 1.0, 2.0, 3.0, 4.0]
    assert sum(len(b.people) for b in batch) >= 3  # one person in each scene: most of them found
    for s, b in zip(scans, batch, strict=True):
        one = detector.detect(s)
        np.testing.assert_allclose(one.legs, b.legs)
        np.testing.assert_allclose(one.people.scores, b.people.scores)
    j = next(b for b in batch if len(b.people)).to_json()
    assert set(j) == {"frame_id", "stamp", "units", "people", "legs"} and j["frame_id"] == "laser"
    assert all(set(p) == {"position", "floor_position", "score", "legs"} for p in j["people"])
    assert all(len(leg["position"]) == 3 and leg["position"][2] == 0.0 for leg in j["legs"])
    for p in j["people"]:  # a person sits between its legs (one leg: on it)
        legs = np.array([j["legs"][i]["position"] for i in p["legs"]])
        np.testing.assert_allclose(p["position"], legs.mean(axis=0), atol=1e-4)


def test_bad_scans_give_empty_results(detector):
    for ranges in (np.zeros(0), np.full(768, np.inf), np.full(768, np.nan), np.zeros(768)):
        det = detector.detect(LaserScan(ranges, -2.35, 0.0061))
        assert det.legs.shape == (0, 2) and len(det.people) == 0 and det.n_clusters == 0
    assert detector.detect_batch([]) == []
    with pytest.raises(NotFittedError):
        LaserLegDetector().detect(LaserScan(np.ones(10), 0, 0.1))


def test_save_load_round_trip_and_refusals(detector, tmp_path):
    path = detector.save(tmp_path / "laser.npz")
    again = LaserLegDetector.load(path)
    rng = np.random.default_rng(5)
    scan, _ = cast(_scene(rng, 2)[0], noise=0.01, rng=rng)
    a, b = detector.detect(scan), again.detect(scan)
    np.testing.assert_array_equal(a.leg_scores, b.leg_scores)
    assert again.training_info_ == {"source": "synthetic test scenes"}
    assert again.config == detector.config
    # a config that changes only pairing is accepted; another feature set is refused
    loose = dataclasses.replace(detector.config, pairing=dataclasses.replace(detector.config.pairing, max_pair_distance=0.8))
    assert LaserLegDetector.load(path, loose).config.pairing.max_pair_distance == 0.8
    other = dataclasses.replace(detector.config, features=FeatureConfig(set="paper"))
    with pytest.raises(ModelFileError, match="features"):
        LaserLegDetector.load(path, other)
    # flip bytes inside the archive: refused, never half-loaded
    raw = bytearray(path.read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(raw))
    with pytest.raises(ModelFileError):
        LaserLegDetector.load(bad)


@pytest.mark.real_data
@pytest.mark.slow
def test_real_bags_held_out_bag_legs(real_file):
    """Train on positive bags 1-4 + the left negative scans; test on positive bag 6 + the rear negative scans.

    Measured (30 trees, seed 0): balanced accuracy 0.851, max F1 0.371 over 18,877 test clusters
    of which 1.4 % are legs; accuracy at the 0.5 threshold 0.949, below the 0.986 of calling
    everything background (the class weights trade accuracy for recall). The bounds sit below.
    """
    from lsn.laser.data import load_negative_bag, load_positive_bag

    seg, feat = PAPER_SEGMENTATION, FeatureConfig(set="leg_tracker")
    d = ("laser", "leg_tracker")
    train = [load_positive_bag(real_file(*d, f"positive_{i}_extracted.bag"), seg, feat) for i in (1, 2, 3, 4)]
    train.append(load_negative_bag(real_file(*d, "negative_2.bag"), seg, feat, topics=("/left_scan",)))
    test = [load_positive_bag(real_file(*d, "positive_6_extracted.bag"), seg, feat),
            load_negative_bag(real_file(*d, "negative_2.bag"), seg, feat, topics=("/rear_scan",))]
    Xtr = np.vstack([s.X for s in train])
    ytr = np.concatenate([s.y for s in train])
    Xte = np.vstack([s.X for s in test])
    yte = np.concatenate([s.y for s in test])
    assert 250 <= yte.sum() <= 303  # positive_6 holds 303 labelled legs; most match one of our clusters
    det = LaserLegDetector(LaserDetectorConfig(features=feat, classifier=ClassifierConfig(n_estimators=30))).fit(Xtr, ytr)
    s = det.classifier_.decision_scores(Xte)
    pred = s >= 0.5
    acc = np.mean(pred == yte)
    balanced = 0.5 * (np.mean(pred[yte == 1]) + np.mean(~pred[yte == 0]))
    best = pr_curve(yte, s)["max_f1"]
    print(f"held-out accuracy {acc:.4f} (all-background {1 - yte.mean():.4f}), balanced {balanced:.3f}, max F1 {best:.3f}")
    assert balanced > 0.8
    assert best > 0.3
    assert acc > 0.9


def test_default_is_the_shipped_model_and_finds_a_leg_pair():
    from lsn.laser.detector import DEFAULT_MODEL

    det = LaserLegDetector.default()
    assert det.training_info_ == LaserLegDetector.load(DEFAULT_MODEL).training_info_
    # Two 6 cm-radius legs 20 cm apart (centres), 1.5 m ahead of the scanner, a wall behind them.
    scene = Scene2D(circles=[[1.5, -0.10, 0.06], [1.5, 0.10, 0.06]], segments=[[4.0, -3.0, 4.0, 3.0]])
    scan, _ = cast(scene, noise=0.004, rng=np.random.default_rng(0))
    out = det.detect(scan)
    assert len(out.legs) == 2  # the wall is background
    assert len(out.people.positions) == 1
    assert abs(out.people.positions[0][0] - 1.5) < 0.15 and abs(out.people.positions[0][1]) < 0.1


def test_one_walker_in_mid_stride_is_one_person_and_two_lone_legs_far_apart_are_two():
    """Two legs a stride apart (0.5 m) score higher alone than as a pair, so each was a person of its own:
    a walker seen as two people side by side. Lone legs closer than ``lone_nms_distance`` are one person;
    farther apart (0.8 m: two people, each seen by one leg) both stay."""
    det = LaserLegDetector.default()
    before = det.with_config(dataclasses.replace(
        det.config, pairing=dataclasses.replace(det.config.pairing, lone_nms_distance=0.0)))
    for x in (1.0, 1.5):
        scene = Scene2D(circles=[[x, -0.25, 0.06], [x, 0.25, 0.06]], segments=[[4.0, -3.0, 4.0, 3.0]])
        scan, _ = cast(scene, noise=0.004, rng=np.random.default_rng(0))
        assert len(before.detect(scan).people.positions) == 2  # the old rule: a person at each leg
        people = det.detect(scan).people
        assert len(people.positions) == 1
        assert abs(people.positions[0][0] - x) < 0.15 and abs(people.positions[0][1]) < 0.3  # at one of the legs
        wide = Scene2D(circles=[[x, -0.4, 0.06], [x, 0.4, 0.06]], segments=[[4.0, -3.0, 4.0, 3.0]])
        scan, _ = cast(wide, noise=0.004, rng=np.random.default_rng(0))
        assert len(det.detect(scan).people.positions) == 2
    with pytest.raises(InputError, match="lone_nms_distance"):
        PairingConfig(lone_nms_distance=-0.1)
