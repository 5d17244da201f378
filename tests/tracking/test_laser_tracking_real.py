"""The laser detector the tracker reads, on the annotated benchmark bag: weak people carry the followed person's track."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.eval.mot import MotFrame, clear_mot
from lsn.io.bag import read_scans_with_tracks
from lsn.laser import LaserLegDetector
from lsn.tracking.people import PeopleTracking
from lsn.tracking.recording import LASER_PERSON_SCORE, laser_tracking_config, laser_tracking_detector


@pytest.fixture(scope="module")
def bench(real_file):
    bag = real_file("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
    return read_scans_with_tracks(bag, "/scan_base2", "/ground_truth_people_tracks")[:2000]


def _tracked(pairs, detector):
    """CLEAR-MOT (0.75 m) of the tracks in the annotated scans, the robot's frame (no odometry: static rule off)."""
    tracking = PeopleTracking(laser_tracking_config(True))
    frames = []
    for (scan, gt), det in zip(pairs, detector.detect_batch([s for s, _ in pairs])):
        tracks = tracking.step_laser(det, scan)
        if gt:
            frames.append(MotFrame.of(np.array([i for i, _ in gt]), np.array([p for _, p in gt]).reshape(-1, 2),
                                      np.array([t.id for t in tracks], dtype=np.int64),
                                      np.array([t.position for t in tracks]).reshape(-1, 2)))
    return clear_mot(frames, 0.75)


def test_the_tracker_reads_the_shipped_people_and_weaker_ones(bench):
    shipped = LaserLegDetector.default()
    reader = laser_tracking_detector(shipped)
    assert reader.config.pairing.min_score == LASER_PERSON_SCORE == 0.1
    assert shipped.config.pairing.min_score == 0.5  # the detector itself is untouched
    scans = [s for s, _ in bench[:500]]
    extra = []
    for a, b in zip(shipped.detect_batch(scans), reader.detect_batch(scans)):
        strong = b.people.scores >= 0.5
        np.testing.assert_array_equal(b.people.positions[strong], a.people.positions)
        np.testing.assert_array_equal(b.people.scores[strong], a.people.scores)
        extra += b.people.scores[~strong].tolist()
    assert len(extra) > 100 and min(extra) >= 0.1


def test_weak_people_carry_the_followed_persons_track(bench):
    # the first 2,000 scans: the followed person is often seen by one leg (person score 0.1-0.5); with the shipped
    # people alone the tracks hold him in 80 % of the annotated scans, with the weak ones continuing tracks in 90 %,
    # at the same precision (measured: 0.800 -> 0.905, precision 1.000 / 0.999, switches 5 -> 3)
    alone = _tracked(bench, LaserLegDetector.default())
    weak = _tracked(bench, laser_tracking_detector(LaserLegDetector.default()))
    assert weak["recall"] >= alone["recall"] + 0.08
    assert weak["precision"] >= 0.99 and weak["mota"] >= 0.88
    assert weak["id_switches"] <= alone["id_switches"]


def test_with_config_keeps_the_fitted_model_and_refuses_other_features():
    shipped = LaserLegDetector.default()
    cfg = shipped.config
    other = dataclasses.replace(cfg, features=dataclasses.replace(cfg.features, contour_points=cfg.features.contour_points + 2))
    with pytest.raises(InputError, match="trained with features"):
        shipped.with_config(other)
    low = shipped.with_config(dataclasses.replace(cfg, classifier=dataclasses.replace(cfg.classifier, threshold=0.2)))
    assert low.classifier_.config.threshold == 0.2 and shipped.classifier_.config.threshold == 0.5
    assert low.person_classifier_ is shipped.person_classifier_
    with pytest.raises(InputError, match="min_score and leg_threshold"):
        laser_tracking_detector(shipped, min_score=1.5)
