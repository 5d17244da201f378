"""The studies' building blocks on inputs with known answers."""

from __future__ import annotations

import numpy as np

from lsn.rgbd.features import FeatureConfig, feature_names
from lsn.studies import rgbd


def test_fuse_detections_merges_repeated_sightings_of_one_place():
    pts = np.array([[0.0, 0.0], [0.2, 0.0], [0.1, 0.1], [3.0, 3.0], [3.1, 3.0], [6.0, 0.0]])
    centres, counts = rgbd.fuse_detections(pts, 0.5)
    assert counts.tolist() == [3, 2, 1]
    np.testing.assert_allclose(centres[0], [0.1, 1 / 30], atol=1e-9)
    np.testing.assert_allclose(centres[1], [3.05, 3.0])


def test_cv_error_is_zero_on_separable_and_half_on_random_labels():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, 5))
    y = (x[:, 0] > 0).astype(int)
    g = np.arange(400) // 4
    rows = rgbd.cv_error(x + 3 * y[:, None], y, g, 5, 0, n_estimators=20, neg_ratio=0)
    assert len(rows) == 5 and max(r["error"] for r in rows) == 0.0
    noise = rng.integers(0, 2, 400)
    rows = rgbd.cv_error(x, noise, g, 5, 0, n_estimators=20, neg_ratio=0)
    assert 0.35 < np.mean([r["balanced_error"] for r in rows]) < 0.65
    for clf in ("adaboost", "svm"):
        rows = rgbd.cv_error(x + 3 * y[:, None], y, g, 5, 0, classifier=clf, neg_ratio=0)
        assert np.mean([r["error"] for r in rows]) < 0.02


def test_balancing_keeps_every_positive_and_ratio_negatives():
    rng = np.random.default_rng(1)
    y = np.r_[np.ones(10, int), np.zeros(100, int)]
    x = np.arange(110.0)[:, None]
    xb, yb, gb = rgbd._balance(x, y, np.arange(110), 2.0, rng)
    assert (yb == 1).sum() == 10 and (yb == 0).sum() == 20 and set(range(10)) <= set(gb.tolist())


def test_base_columns_are_the_paper_descriptor():
    cols = rgbd.base_columns()
    assert len(cols) == len(feature_names(FeatureConfig(extra=False))) == 32
    assert feature_names(FeatureConfig(extra=True))[: len(cols)] == feature_names(FeatureConfig(extra=False))


def test_subjects_vary_in_build_and_height_and_are_reproducible():
    a, b = rgbd.subjects(10, 0), rgbd.subjects(10, 0)
    assert [s.height for s in a] == [s.height for s in b]
    h = sorted(s.height for s in a)
    assert h[0] == 1.55 and abs(h[-1] - 1.92) < 1e-9
    assert max(s.build for s in a) - min(s.build for s in a) > 0.7
