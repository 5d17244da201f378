"""Tables 4, 5 and 6 of the laser paper: the random forest on held-out bags, unbalanced and balanced.

Split by recording, never by shuffled scans: training = positive bags 1-4 and the left and
right scanners of negative_2.bag; test = positive bags 6 and 7 and its rear scanner.

* Table 4: accuracy, precision, recall and F1 on the training set (5-fold CV over blocks of
  20 scans) and on the test set, for the leg class and as Weka's class-weighted averages
  (the paper's table reads like the latter: its accuracy equals its recall).
* Tables 5-6: the balanced sets: near-duplicate clusters removed (no two clusters of a class
  within ``--eps`` in standardised feature space) and as many background clusters as legs
  drawn; the forest trained on the balanced training set and tested on the balanced test
  set; its contingency table.

Writes results/laser_heldout/ (or --out): table4.csv, table5.csv, table6.csv, pr_test.csv,
config.json, heldout.png.

    python experiments/laser_heldout.py            # the full study
    python experiments/laser_heldout.py --quick    # two small bags, few trees (the test)
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from lsn.config import to_dict
from lsn.eval.metrics import pr_curve
from lsn.laser.classifiers import ClassifierConfig, LegClassifier
from lsn.laser.data import LEG_TRACKER_DIR, ClusterSet, load_negative_bag, load_positive_bag
from lsn.laser.features import FeatureConfig
from lsn.laser.segmentation import PAPER_SEGMENTATION, SegmentationConfig
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.laser_evaluation import balanced_subset, binary_scores, block_folds, weighted_scores

logger = logging.getLogger("laser_heldout")

PAPER_T4 = {"train": {"accuracy": 0.968, "precision": 0.967, "recall": 0.968, "f1": 0.967},
            "test": {"accuracy": 0.933, "precision": 0.947, "recall": 0.933, "f1": 0.939}}
PAPER_T5 = {"accuracy": 0.96, "precision": 0.96, "recall": 0.96, "f1": 0.96}
PAPER_T6 = {"pred_pos_obs_pos": 96.7, "pred_pos_obs_neg": 3.3, "pred_neg_obs_pos": 4.7, "pred_neg_obs_neg": 95.3}


def load_split(feat: FeatureConfig, seg: SegmentationConfig, quick: bool) -> tuple[ClusterSet, ClusterSet]:
    from lsn.data import data_path

    def pos(i: int) -> ClusterSet:
        return load_positive_bag(data_path(*LEG_TRACKER_DIR, f"positive_{i}_extracted.bag"), seg, feat)

    neg_bag = data_path(*LEG_TRACKER_DIR, "negative_2.bag")
    if quick:
        train = ClusterSet.concatenate([pos(2), load_negative_bag(neg_bag, seg, feat, topics=("/left_scan",))])
        test = ClusterSet.concatenate([pos(1), load_negative_bag(neg_bag, seg, feat, topics=("/rear_scan",))])
        return train, test
    train = ClusterSet.concatenate([pos(i) for i in (1, 2, 3, 4)]
                                   + [load_negative_bag(neg_bag, seg, feat, topics=("/left_scan", "/right_scan"))])
    test = ClusterSet.concatenate([pos(6), pos(7), load_negative_bag(neg_bag, seg, feat, topics=("/rear_scan",))])
    return train, test


def _row(name: str, feat: str, split: str, y: np.ndarray, s: np.ndarray, thr: float) -> dict:
    b = binary_scores(y, s, thr)
    return {"features": feat, "classifier": name, "set": split, "n": b["n"], "legs": b["positives"],
            "accuracy": b["accuracy"], "precision": b["precision"], "recall": b["recall"], "f1": b["f1"],
            **weighted_scores(y, s, thr), "balanced_accuracy": b["balanced_accuracy"], "max_f1": b["max_f1"],
            "tp": b["tp"], "fp": b["fp"], "fn": b["fn"], "tn": b["tn"]}


def run(out: Path, quick: bool, seed: int, eps: float, feature_sets: list[str]) -> dict:
    seg = PAPER_SEGMENTATION  # the paper's 0.13 m jumps, 3 points
    n_trees = 5 if quick else 100
    forests = {
        "random_forest": ClassifierConfig(n_estimators=n_trees, min_samples_leaf=1, class_weight="none"),
        "random_forest_balanced_weights": ClassifierConfig(n_estimators=n_trees, min_samples_leaf=5, class_weight="balanced"),
    }
    t4, t5, t6, pr_rows = [], [], [], []
    t0 = time.perf_counter()
    for fs in feature_sets:
        train, test = load_split(FeatureConfig(set=fs), seg, quick)
        logger.info("%s: train %d clusters (%d legs), test %d (%d legs)", fs, len(train), train.y.sum(), len(test), test.y.sum())
        for name, ccfg in forests.items():
            # training row: 5-fold CV over blocks of 20 scans of the training recordings
            n_folds = 3 if quick else 5
            fold = block_folds(train, n_folds, 20, np.random.default_rng(seed))
            cv = np.zeros(len(train))
            for k in range(n_folds):
                te = fold == k
                cv[te] = LegClassifier(ccfg, random_state=seed).fit(train.X[~te], train.y[~te]).decision_scores(train.X[te])
            t4.append(_row(name, fs, f"train ({n_folds}-fold CV)", train.y, cv, 0.5))
            clf = LegClassifier(ccfg, random_state=seed).fit(train.X, train.y)
            s = clf.decision_scores(test.X)
            t4.append(_row(name, fs, "test (held-out bags)", test.y, s, 0.5))
            c = pr_curve(test.y, s)
            pr_rows += [{"features": fs, "classifier": name, "precision": p, "recall": r, "threshold": t}
                        for p, r, t in zip(c["precision"], c["recall"], c["thresholds"])]
            logger.info("%s %s test: %s", fs, name, {k: round(v, 3) for k, v in t4[-1].items() if isinstance(v, float)})
        # Tables 5-6: balanced sets
        rng = np.random.default_rng(seed)
        btrain = balanced_subset(train, eps, rng)
        btest = balanced_subset(test, eps, rng)
        ccfg = forests["random_forest"]
        clf = LegClassifier(ccfg, random_state=seed).fit(btrain.X, btrain.y)
        s = clf.decision_scores(btest.X)
        row = _row("random_forest", fs, "balanced test", btest.y, s, 0.5)
        row["train_legs"], row["train_background"] = int(btrain.y.sum()), int((btrain.y == 0).sum())
        row["dedup_eps"] = eps
        row["train_legs_before"], row["train_background_before"] = int(train.y.sum()), int((train.y == 0).sum())
        t5.append(row)
        tp, fp, fn, tn = row["tp"], row["fp"], row["fn"], row["tn"]
        t6.append({"features": fs,
                   "obs_pos_pred_pos_pct": 100 * tp / max(tp + fn, 1), "obs_pos_pred_neg_pct": 100 * fn / max(tp + fn, 1),
                   "obs_neg_pred_pos_pct": 100 * fp / max(fp + tn, 1), "obs_neg_pred_neg_pct": 100 * tn / max(fp + tn, 1),
                   "tp": tp, "fn": fn, "fp": fp, "tn": tn})
        logger.info("%s balanced: %s", fs, {k: round(v, 3) for k, v in row.items() if isinstance(v, float)})
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "table4.csv", t4)
    write_csv(out / "table5.csv", t5)
    write_csv(out / "table6.csv", t6)
    write_csv(out / "pr_test.csv", pr_rows)
    write_json(out / "paper.json", {"table4": PAPER_T4, "table5": PAPER_T5, "table6_percent": PAPER_T6})
    write_run_config(out, {"quick": quick, "seed": seed, "dedup_eps": eps, "feature_sets": feature_sets,
                           "segmentation": to_dict(seg), "classifiers": {k: to_dict(v) for k, v in forests.items()},
                           "split": {"train": "positive 1-4 + negative_2 left, right", "test": "positive 6, 7 + negative_2 rear"}
                           if not quick else {"train": "positive 2 + negative_2 left", "test": "positive 1 + negative_2 rear"},
                           "seconds": time.perf_counter() - t0})
    plot(out)
    return {"table4": t4, "table5": t5, "table6": t6}


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()

    rows = read_csv(Path(results_dir) / "pr_test.csv")
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for key in dict.fromkeys((r["features"], r["classifier"]) for r in rows):
        sel = [r for r in rows if (r["features"], r["classifier"]) == key]
        ax.plot([float(r["recall"]) for r in sel], [float(r["precision"]) for r in sel], label=f"{key[1]} ({key[0]})")
    ax.set_xlabel("recall")
    ax.set_ylabel("precision")
    ax.set_title("random forest on the held-out bags")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=7)
    path = save_figure(fig, Path(results_dir) / "heldout.png")
    return [path]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="tiny run for the test suite")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_heldout)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eps", type=float, default=0.1, help="near-duplicate radius in standardised feature space (default 0.1)")
    p.add_argument("--features", nargs="+", default=None, help="feature sets (default: paper leg_tracker)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out = args.out or results_root() / "laser_heldout"
    sets = args.features or (["paper"] if args.quick else ["paper", "leg_tracker"])
    run(out, args.quick, args.seed, args.eps, sets)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
