"""The --quick preset of every laser study runs and writes tables with a real property of the numbers."""

from __future__ import annotations

import pytest

from lsn.studies import experiment
from lsn.studies.experiment import read_csv

pytestmark = [pytest.mark.real_data, pytest.mark.slow]  # each runs a whole study (1-5 s)


def _run(name: str, out, *extra: str) -> None:
    assert experiment.run(name, ["--quick", "--out", str(out), *extra]) == 0
    assert (out / "config.json").is_file()


def test_table3_quick(real_data, tmp_path):
    _run("laser_table3", tmp_path)
    rows = read_csv(tmp_path / "table3.csv")
    assert {r["classifier"] for r in rows} == {"random_forest", "decision_tree", "mlp", "adaboost"}
    folds = read_csv(tmp_path / "folds.csv")
    assert len([f for f in folds if f["classifier"] == "random_forest"]) == 2 * 3
    for r in rows:  # at the paper's 1:9.2 class ratio every classifier is near or above "all background"
        assert float(r["accuracy_mean"]) > float(r["majority_baseline"]) - 0.06
    assert (tmp_path / "table3.png").is_file()


def test_heldout_quick(real_data, tmp_path):
    _run("laser_heldout", tmp_path)
    t5 = read_csv(tmp_path / "table5.csv")[0]
    assert int(t5["legs"]) * 2 == int(t5["n"])  # balanced test set
    assert int(t5["train_legs"]) == int(t5["train_background"])
    t6 = read_csv(tmp_path / "table6.csv")[0]
    # the confusion matrix covers the balanced test set: its legs, then as many background clusters
    assert int(t6["tp"]) + int(t6["fn"]) == int(t5["legs"]) == int(t6["fp"]) + int(t6["tn"])
    # the balanced forest beats a coin on both classes (measured 70 % of legs, 73 % of background)
    assert float(t5["accuracy"]) > 0.6
    assert float(t6["obs_pos_pred_pos_pct"]) > 55.0 and float(t6["obs_neg_pred_neg_pct"]) > 55.0
    assert len(read_csv(tmp_path / "table4.csv")) == 4


def test_sources_quick(real_data, tmp_path):
    _run("laser_sources", tmp_path)
    rows = read_csv(tmp_path / "maxf1.csv")
    assert len(rows) == 3 * 4
    assert {(r["train"], r["test"]) for r in rows} == {(a, b) for a in ("real", "sim") for b in ("real", "sim")}
    sim_sim = [float(r["max_f1"]) for r in rows if r["train"] == "sim" and r["test"] == "sim"]
    assert min(sim_sim) > 0.5  # true simulated labels are learnable
    assert (tmp_path / "pr_curves.png").is_file()
    # realism: real and simulated legs are 5-25 cm wide; KS distances are distances
    ks = read_csv(tmp_path / "realism_ks.csv")
    assert len(ks) == 2 * 12 and all(0.0 <= float(r["ks_real_vs_sim"]) <= 1.0 for r in ks)
    width = {r["class"]: (float(r["median_real"]), float(r["median_sim"])) for r in ks if r["feature"] == "width"}
    assert all(0.05 < w < 0.25 for w in width["leg"])
    feats = read_csv(tmp_path / "features.csv")
    assert {r["source"] for r in feats} == {"real", "sim"} and {r["class"] for r in feats} == {"leg", "background"}


def test_people_quick(real_data, tmp_path):
    _run("laser_people", tmp_path)
    rows = read_csv(tmp_path / "people.csv")
    def recall(single: str) -> float:
        return next(float(r["recall"]) for r in rows if r["single_leg"] == single and r["people"] == "all people"
                    and r["radius_m"] == "0.75" and r["fp_counted_in"] == "annotated")
    # lone legs as people can only add detections
    assert recall("always") >= recall("occluded") >= recall("never") - 1e-12
    assert recall("always") > 0.3
    assert (tmp_path / "people.png").is_file()


def test_autolabel_quick(tmp_path):
    _run("laser_autolabel", tmp_path)
    rows = read_csv(tmp_path / "agreement.csv")
    def prec(tol: str, delay: str = "0") -> float:
        return next(float(r["precision"]) for r in rows if r["depth_tolerance_m"] == tol
                    and r["camera_delay_s"] == delay and r["lateral_tolerance_m"] == "0")
    assert prec("0.25") > prec("none")  # the depth check rejects background inside a person's mask
    assert prec("0.25") > 0.9
    # three training sets tested on the held-out simulated sequences; the auto labels cover only
    # the clusters in the camera's view, a subset of all clusters
    tr = {r["trained_on"]: r for r in read_csv(tmp_path / "training.csv")}
    assert list(tr) == ["auto labels", "true labels (same clusters)", "true labels (all clusters)"]
    assert {r["tested_on"] for r in tr.values()} == {"sim held-out sequences"}
    assert int(tr["auto labels"]["train_clusters"]) == int(tr["true labels (same clusters)"]["train_clusters"])
    assert int(tr["auto labels"]["train_clusters"]) < int(tr["true labels (all clusters)"]["train_clusters"])
    assert all(0.0 < float(r["max_f1"]) <= 1.0 for r in tr.values())


def test_realscan_quick(real_data, tmp_path):
    import json

    _run("laser_realscan", tmp_path, "--parts", "benchmark", "negative")
    fig = json.loads((tmp_path / "figures.json").read_text())
    # the shipped model never saw /rear_scan: that topic alone makes the false-people figure
    held = {k: v["held_out"] for k, v in fig["negative_topics"].items()}
    assert held == {"negative_2.bag:/left_scan": False, "negative_2.bag:/right_scan": False,
                    "negative_2.bag:/rear_scan": True}
    assert fig["negative_false_people_per_scan"] == fig["negative_topics"]["negative_2.bag:/rear_scan"]["false_people_per_scan"]
    rows = read_csv(tmp_path / "benchmark.csv")
    # a higher person threshold never finds more of the followed person
    sweep = [r for r in rows if r["radius_m"] == "0.5" and r["fp_counted_in"] == "all"]
    recalls = [float(r["recall"]) for r in sorted(sweep, key=lambda r: float(r["min_score"]))]
    assert all(a >= b - 1e-12 for a, b in zip(recalls, recalls[1:])) and 0.3 < fig["benchmark_recall_0.5m"] <= 1.0
    # the tracks fill the single scans' gaps (--quick: the first 1,500 scans)
    assert fig["benchmark_tracks_recall_0.5m"] >= fig["benchmark_recall_0.5m"] + 0.1
    assert fig["benchmark_tracks_f1_0.5m"] > fig["benchmark_f1_0.5m"]


def test_realscan_misses_quick(tmp_path):
    import json

    _run("laser_realscan", tmp_path, "--parts", "sim", "misses")
    fig = json.loads((tmp_path / "figures.json").read_text())
    rows = read_csv(tmp_path / "misses.csv")
    for scanner, recall in fig["sim_recall_3m"].items():
        n = {r["people"]: int(r["n"]) for r in rows if r["scanner"] == scanner}
        # the people it describes are those the recall counts, found the same way
        assert abs(n["found"] / (n["found"] + n["missed"]) - recall) < 1e-9
        missed = next(r for r in rows if r["scanner"] == scanner and r["people"] == "missed")
        shares = sum(float(missed[k]) for k in ("share_0_clusters", "share_1_cluster", "share_2plus_clusters"))
        assert abs(shares - 1.0) < 1e-5 or n["missed"] == 0  # the table holds 6 significant digits


def test_realscan_steps_quick(real_data, tmp_path):
    import json

    _run("laser_realscan", tmp_path, "--parts", "benchmark", "negative", "steps")
    fig = json.loads((tmp_path / "figures.json").read_text())
    rows = {int(r["factor"]): r for r in read_csv(tmp_path / "steps.csv")}
    assert sorted(rows) == [1, 2, 3, 4]
    # every k-th beam: the step grows k-fold, the beams shrink to ceil(n / k)
    n1 = int(rows[1]["benchmark_beams"])
    for k, r in rows.items():
        assert int(r["benchmark_beams"]) == -(-n1 // k)
        assert abs(float(r["benchmark_step_deg"]) / float(rows[1]["benchmark_step_deg"]) - k) < 1e-5  # 6 digits
    # the full-resolution row is the benchmark and negative parts' figure, scored the same way
    assert abs(float(rows[1]["benchmark_f1"]) - fig["benchmark_f1_0.5m"]) < 1e-5
    rear = fig["negative_topics"]["negative_2.bag:/rear_scan"]["false_people_per_scan"]
    assert abs(float(rows[1]["negative_2:rear_scan_false_people_per_scan"]) - rear) < 1e-5
    # what training saw: the shipped model read /left_scan and /right_scan at 1-3x, never 4x, never /rear_scan
    assert rows[1]["negative_2:left_scan_in_training"] == "True" and rows[3]["negative_2:right_scan_in_training"] == "True"
    assert rows[4]["negative_2:left_scan_in_training"] == "False"
    assert all(r["negative_2:rear_scan_in_training"] == "False" for r in rows.values())


def test_realscan_background_quick(real_data, tmp_path):
    _run("laser_realscan", tmp_path, "--parts", "background")
    rows = read_csv(tmp_path / "background.csv")
    by = {(r["recording"], r["scanner"], r["background"]): r for r in rows}
    assert {k[2] for k in by} == {"off", "static only", "on (default)"}
    for (rec, scanner, run), static in by.items():
        if run != "static only":
            continue
        off, on = by[(rec, scanner, "off")], by[(rec, scanner, "on (default)")]
        # the static background only takes people away; the still scanner's lower threshold only adds them
        assert float(static["false_people_per_scan"]) <= float(off["false_people_per_scan"]) + 1e-12
        if static["recall"]:
            assert float(static["recall"]) <= float(off["recall"]) + 1e-12
            assert float(on["recall"]) >= float(static["recall"]) - 1e-12
        if rec.startswith("benchmark"):  # the robot moves: never still, nothing it follows is static
            assert static == {**off, "background": "static only"} and on == {**off, "background": "on (default)"}
    # a still scanner's furniture: the simulated rooms hold far fewer false people with it
    sim = [(float(by[k]["false_people_per_scan"]), float(by[k[:2] + ("off",)]["false_people_per_scan"]))
           for k in by if k[0].startswith("simulated") and k[2] == "static only"]
    assert len(sim) == 12 and sum(s for s, _ in sim) < 0.5 * sum(o for _, o in sim)
    walk = [(float(by[k]["recall_walking"]), float(by[k[:2] + ("static only",)]["recall_walking"]))
            for k in by if k[0].startswith("simulated furnished rooms with 3") and k[2] == "on (default)"]
    assert sum(on for on, _ in walk) > sum(st for _, st in walk)  # the lower threshold finds more walkers
