"""experiments/laser_figs.py: PR curves at another class ratio, and its --quick run."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.eval.metrics import pr_curve
from lsn.studies import experiment
from lsn.studies.experiment import read_csv
from lsn.studies.laser_evaluation import weighted_scores

figs = experiment.load("laser_figs")


def test_weighted_pr_curve_at_weight_one_is_the_plain_curve():
    rng = np.random.default_rng(3)
    y = rng.random(400) < 0.1
    s = np.round(rng.random(400) + 0.4 * y, 2)  # ties included
    a, b = figs.weighted_pr_curve(y, s, 1.0), pr_curve(y, s)
    assert a["max_f1"] == pytest.approx(b["max_f1"])
    np.testing.assert_allclose(a["precision"], b["precision"])
    np.testing.assert_allclose(a["recall"], b["recall"])


def test_background_weight_scales_the_false_positives():
    # 2 legs scored 0.9, 0.3; 8 background clusters, two of them above 0.5
    y = np.array([1, 1, 0, 0, 0, 0, 0, 0, 0, 0], dtype=bool)
    s = np.array([0.9, 0.3, 0.8, 0.6, 0.2, 0.1, 0.1, 0.1, 0.1, 0.1])
    at = figs.scores_at(y, s, 0.5, 0.25)  # 2 false positives count as 0.5
    assert at["leg_precision"] == pytest.approx(1 / 1.5)
    assert at["leg_recall"] == pytest.approx(0.5)
    assert at["leg_f1"] == pytest.approx(2 * (2 / 3) * 0.5 / (2 / 3 + 0.5))
    # at weight one the weighted F1 is Weka's class-weighted average
    assert figs.scores_at(y, s, 0.5, 1.0)["weighted_f1"] == pytest.approx(weighted_scores(y, s, 0.5)["weighted_f1"])
    c = figs.weighted_pr_curve(y, s, 0.25)
    # threshold 0.9: P 1, R 0.5 (F1 0.667); 0.6: 1 leg, 0.5 fp -> P 2/3; 0.3: 2 legs, 0.5 fp -> P 0.8, R 1 (F1 0.889)
    assert c["max_f1"] == pytest.approx(2 * 0.8 / 1.8)
    assert c["max_f1_threshold"] == pytest.approx(0.3)


@pytest.mark.real_data
@pytest.mark.slow
def test_laser_figs_quick(real_data, tmp_path):
    assert experiment.run("laser_figs", ["--quick", "--out", str(tmp_path)]) == 0
    rows = read_csv(tmp_path / "maxf1.csv")
    assert {(r["figure"], r["model"], r["train"]) for r in rows} == {
        ("fig9", "adaboost_arras", "sim"), ("fig10", "adaboost_arras", "real"),
        ("fig10", "rf_leg_tracker", "real"), ("fig10", "rf_paper", "real")}
    for fig, model in {(r["figure"], r["model"]) for r in rows}:
        ours, paper = (next(r for r in rows if (r["figure"], r["model"], r["class_ratio"]) == (fig, model, k))
                       for k in ("ours", "paper"))
        # fewer background clusters per leg (the paper's 10.85 against 40-60 here) can only raise precision
        assert float(paper["background_per_leg"]) == pytest.approx(7554 / 696, rel=1e-4)  # the CSV keeps 6 digits
        assert float(ours["background_per_leg"]) > 20
        assert float(paper["max_f1"]) >= float(ours["max_f1"])
        assert float(paper["leg_recall_at_0.5"]) == pytest.approx(float(ours["leg_recall_at_0.5"]))
    assert (tmp_path / "fig9.png").is_file() and (tmp_path / "fig10.png").is_file()
