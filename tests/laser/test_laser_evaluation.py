"""Study helpers: grouped folds, balanced sets, near-duplicate removal, people counts, simulated truth labels."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.laser.data import ClusterSet
from lsn.studies.laser_evaluation import (
    balanced_subset,
    binary_scores,
    block_folds,
    people_counts,
    remove_near_duplicates,
    weighted_scores,
)


def _set(n_scans: int = 200, per_scan: int = 5) -> ClusterSet:
    rng = np.random.default_rng(0)
    scan = np.repeat(np.arange(n_scans), per_scan)
    y = (rng.random(scan.size) < 0.1).astype(int)
    X = rng.normal(size=(scan.size, 3)) + y[:, None]
    group = (scan >= n_scans // 2).astype(int)
    return ClusterSet(X, y, group, scan % (n_scans // 2), np.zeros((scan.size, 2)), ["a", "b"], ("f0", "f1", "f2"))


def test_block_folds_keep_neighbouring_scans_together():
    cs = _set()
    fold = block_folds(cs, 5, 20, np.random.default_rng(1))
    assert set(np.unique(fold)) == set(range(5))
    key = cs.group * 1000 + cs.scan // 20
    for k in np.unique(key):
        assert np.unique(fold[key == k]).size == 1  # a block never straddles folds
    # another seed deals the blocks differently
    assert np.any(block_folds(cs, 5, 20, np.random.default_rng(2)) != fold)


def test_near_duplicates_and_balance():
    X = np.array([[0.0, 0.0], [0.001, 0.0], [5.0, 5.0], [5.0, 5.001], [10.0, 0.0]])
    keep = remove_near_duplicates(X, 0.05, np.random.default_rng(0))
    assert keep.size == 3
    cs = _set()
    b = balanced_subset(cs, 0.01, np.random.default_rng(0))
    assert b.y.sum() * 2 == len(b) and b.y.sum() > 50


def test_scores():
    y = np.array([1, 1, 0, 0, 0, 0])
    s = np.array([0.9, 0.4, 0.6, 0.1, 0.2, 0.3])
    b = binary_scores(y, s, 0.5)
    assert (b["tp"], b["fp"], b["fn"], b["tn"]) == (1, 1, 1, 3)
    assert b["precision"] == 0.5 and b["recall"] == 0.5 and b["accuracy"] == pytest.approx(4 / 6)
    assert b["max_f1"] == pytest.approx(0.8)  # threshold 0.4: tp 2, fp 1
    w = weighted_scores(y, s, 0.5)
    assert w["weighted_recall"] == pytest.approx(b["accuracy"])  # Weka's weighted recall is the accuracy


def test_people_counts_where_false_positives_count():
    from lsn.laser.detector import LaserDetection
    from lsn.laser.people import People

    def det(*pts):
        p = np.array(pts, dtype=float).reshape(-1, 2)
        return LaserDetection(0.0, p, np.ones(len(p)), People(p, np.ones(len(p)), np.zeros((len(p), 2), int)), 3)

    dets = [det([1.0, 0.0], [3.0, 3.0]), det([2.0, 0.0])]
    truths = [[(2, np.array([1.2, 0.1]))], []]
    c = people_counts(dets, truths, 0.5, count_fp="annotated")
    assert (c.tp, c.fp, c.fn) == (1, 1, 0)  # the stray in the unannotated scan is not counted
    c = people_counts(dets, truths, 0.5, count_fp="all")
    assert (c.tp, c.fp, c.fn) == (1, 2, 0)
    c = people_counts(dets, truths, 0.1, count_fp="annotated")
    assert (c.tp, c.fp, c.fn) == (0, 2, 1)


def test_simulated_truth_labels():
    from lsn.laser.segmentation import SegmentationConfig, segment_scan
    from lsn.sim.analytic_laser import Scene2D, cast
    from lsn.studies.laser_sim import truth_labels

    scan, hit = cast(Scene2D(circles=[[2.0, 0.0, 0.06]], segments=[[4.0, -1.0, 4.0, 1.0]]))
    seg = segment_scan(scan, SegmentationConfig(max_width=5.0))
    person_id = np.where(hit == 0, 7, -1)[None, :]
    y = truth_labels(seg, person_id)
    assert y.sum() == 1 and y[np.argmin(seg.centroids()[:, 0])] == 1
