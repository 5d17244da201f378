"""experiments/classifier_comparison.py --quick: three classifiers x two descriptors, all better than chance."""

from __future__ import annotations

import pytest

from lsn.studies import experiment
from lsn.studies.experiment import read_csv


@pytest.mark.slow
def test_quick_classifier_comparison(tmp_path):
    out = tmp_path / "classifier_comparison"
    assert experiment.run("classifier_comparison", ["--quick", "--out", str(out), "--no-progress", "--no-cache"]) == 0
    rows = read_csv(out / "comparison.csv")
    assert {(r["classifier"], r["features"]) for r in rows} == {
        (c, f) for c in ("random_forest", "adaboost", "svm") for f in ("base", "base+extra")}
    assert all(r["dataset"] == "training" and int(r["folds"]) == 3 for r in rows)
    # the descriptor separates people from furniture: every classifier far better than chance (50 %)
    assert all(float(r["balanced_error_pct"]) < 40.0 for r in rows)
    assert experiment.plot(out) == [out / "comparison.png"]


@pytest.mark.slow
def test_training_features_skip_a_frame_where_the_camera_saw_nothing(monkeypatch):
    """A camera drawn against a wall sees nothing; the study's training set skips that frame.

    Before, ``det.segment`` refused it ("the cloud has no finite point") and the whole
    classifier comparison stopped.
    """
    import dataclasses
    import functools

    import numpy as np

    from lsn.studies import rgbd

    # three frames, without the default's 180 desk-clutter placement frames, to keep it short
    monkeypatch.setattr(rgbd, "TrainingConfig", functools.partial(rgbd.TrainingConfig, n_placement_frames=0))
    real = rgbd.simulate_frames
    x0, y0, g0 = rgbd.training_features(3, seed=7)

    def with_a_blind_frame(cfg):
        frames = real(cfg)
        kind, first = next(frames)
        yield kind, dataclasses.replace(first, points=np.full_like(first.points, np.nan))
        yield kind, first
        yield from frames

    monkeypatch.setattr(rgbd, "simulate_frames", with_a_blind_frame)
    x, y, g = rgbd.training_features(3, seed=7)
    np.testing.assert_array_equal(x, x0)
    np.testing.assert_array_equal(y, y0)
    np.testing.assert_array_equal(g, g0 + 1)  # the blind frame counts as a frame but gives no cluster
