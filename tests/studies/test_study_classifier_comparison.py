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
