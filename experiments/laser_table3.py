"""Table 3 of the laser paper: ten repetitions of 10-fold cross-validation, accuracy per classifier.

Data: the clusters of the six leg_tracker positive bags and negative_2.bag (real scans).
Folds never split neighbouring scans: blocks of ``--block`` consecutive scans of one
recording are dealt to folds at random (each repetition a new deal). The paper's set had
2,100 legs and 19,337 background clusters (1 : 9.2); ``--neg-ratio`` draws that many
background clusters per leg (0 keeps all, 1 : 46 here). Classifiers as in the paper's
Weka runs: random forest (30 trees), J48-like entropy tree, MLP (one hidden layer of 16, 100
epochs; 2 repetitions only, it is slow on 2 shared cores), and AdaBoost with 50
stumps (the baseline of section 4.1), on the paper's three features and on the
leg_tracker set.

Writes results/laser_table3/ (or --out): table3.csv (mean and std of accuracy per
classifier and feature set), folds.csv (every fold), config.json, table3.png.

    python experiments/laser_table3.py            # the full study
    python experiments/laser_table3.py --quick    # 2 repetitions of 3 folds on two bags (the test)
"""

from __future__ import annotations

import argparse
import logging
import time
import warnings
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed
from sklearn.exceptions import ConvergenceWarning

from lsn.config import to_dict
from lsn.laser.classifiers import ClassifierConfig, LegClassifier
from lsn.laser.data import LEG_TRACKER_DIR, ClusterSet, load_leg_tracker, load_negative_bag, load_positive_bag
from lsn.laser.features import FeatureConfig
from lsn.laser.segmentation import PAPER_SEGMENTATION
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.laser_evaluation import binary_scores, block_folds

logger = logging.getLogger("laser_table3")

PAPER = {"J48": 96.34, "Multilayer Perceptron": 90.20, "Random Forest": 96.75, "PART": 95.40}


def classifiers(quick: bool) -> dict[str, ClassifierConfig]:
    return {
        "random_forest": ClassifierConfig(kind="random_forest", n_estimators=10 if quick else 30, min_samples_leaf=1,
                                          class_weight="none"),
        "decision_tree": ClassifierConfig(kind="decision_tree", min_samples_leaf=2, class_weight="none"),
        "mlp": ClassifierConfig(kind="mlp", mlp_hidden=(16,), mlp_max_iter=30 if quick else 100),
        "adaboost": ClassifierConfig(kind="adaboost", adaboost_stumps=50),
    }


def _one_repeat(X: np.ndarray, y: np.ndarray, fold: np.ndarray, folds: int, ccfg: ClassifierConfig,
                seed: int) -> list[dict]:
    """One repetition of k-fold CV: per fold the test size, accuracy, F1 and balanced accuracy."""
    warnings.filterwarnings("ignore", category=ConvergenceWarning)
    out = []
    for k in range(folds):
        te = fold == k
        clf = LegClassifier(ccfg, random_state=seed).fit(X[~te], y[~te])
        s = binary_scores(y[te], clf.decision_scores(X[te]), 0.5)
        out.append({"n_test": s["n"], "accuracy": s["accuracy"], "f1": s["f1"], "balanced_accuracy": s["balanced_accuracy"]})
    return out


def run(out: Path, quick: bool, seed: int, repeats: int, folds: int, block: int, neg_ratio: float,
        feature_sets: list[str], other_repeats: int, mlp_repeats: int, jobs: int = 1) -> dict:
    from lsn.data import data_path

    seg = PAPER_SEGMENTATION  # the paper's 0.13 m jumps, 3 points
    rng = np.random.default_rng(seed)
    rows, summary = [], []
    t_start = time.perf_counter()
    for i_fs, fs in enumerate(feature_sets):
        feat = FeatureConfig(set=fs)
        if quick:  # one small positive bag and one negative topic
            cs = ClusterSet.concatenate([
                load_positive_bag(data_path(*LEG_TRACKER_DIR, "positive_2_extracted.bag"), seg, feat),
                load_negative_bag(data_path(*LEG_TRACKER_DIR, "negative_2.bag"), seg, feat, topics=("/left_scan",)),
            ])
        else:
            cs = load_leg_tracker(seg, feat)
        if neg_ratio > 0:
            sub_rng = np.random.default_rng(seed)
            p_idx = np.flatnonzero(cs.y == 1)
            n_idx = np.flatnonzero(cs.y == 0)
            n_keep = min(n_idx.size, int(round(neg_ratio * p_idx.size)))
            mask = np.zeros(len(cs), dtype=bool)
            mask[p_idx] = True
            mask[sub_rng.choice(n_idx, n_keep, replace=False)] = True
            cs = cs.subset(mask)
        logger.info("%s: %d clusters, %d legs", fs, len(cs), int(cs.y.sum()))
        tasks = []
        for name, ccfg in classifiers(quick).items():
            n_rep = repeats if i_fs == 0 else min(repeats, other_repeats)
            if name == "mlp":
                n_rep = min(n_rep, mlp_repeats)
            for r in range(n_rep):
                tasks.append((name, ccfg, r, int(rng.integers(2**62))))
        results = Parallel(n_jobs=jobs)(
            delayed(_one_repeat)(cs.X, cs.y, block_folds(cs, folds, block, np.random.default_rng(fseed)), folds, ccfg,
                                 seed + r)
            for name, ccfg, r, fseed in tasks
        )
        for (name, _, r, _), res in zip(tasks, results):
            rows += [{"features": fs, "classifier": name, "repeat": r, "fold": k, **v} for k, v in enumerate(res)]
        for name in classifiers(quick):
            sel = [row for row in rows if row["features"] == fs and row["classifier"] == name]
            accs = [row["accuracy"] for row in sel]
            summary.append({"features": fs, "classifier": name, "clusters": len(cs), "legs": int(cs.y.sum()),
                            "accuracy_mean": float(np.mean(accs)), "accuracy_std": float(np.std(accs)),
                            "f1_mean": float(np.mean([row["f1"] for row in sel])), "folds": len(accs),
                            "repeats": len({row["repeat"] for row in sel}),
                            "majority_baseline": float(1 - cs.y.mean())})
            logger.info("%s %s: accuracy %.4f +- %.4f", fs, name, np.mean(accs), np.std(accs))
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "folds.csv", rows)
    write_csv(out / "table3.csv", summary)
    write_json(out / "paper.json", {"table3_accuracy_percent": PAPER, "class_ratio": "2100 legs : 19337 background"})
    write_run_config(out, {
        "quick": quick, "seed": seed, "repeats": repeats, "folds": folds, "block_scans": block, "neg_ratio": neg_ratio,
        "feature_sets": feature_sets, "repeats_of_other_feature_sets": other_repeats, "mlp_repeats": mlp_repeats, "jobs": jobs, "segmentation": to_dict(seg),
        "classifiers": {k: to_dict(v) for k, v in classifiers(quick).items()},
        "seconds": time.perf_counter() - t_start,
    })
    plot(out)
    return {"summary": summary}


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()

    rows = read_csv(Path(results_dir) / "table3.csv")
    sets = sorted({r["features"] for r in rows})
    names = list(dict.fromkeys(r["classifier"] for r in rows))
    fig, ax = plt.subplots(figsize=(7, 4))
    width = 0.8 / max(len(sets), 1)
    for i, fs in enumerate(sets):
        vals = [next((float(r["accuracy_mean"]) for r in rows if r["features"] == fs and r["classifier"] == n), np.nan)
                for n in names]
        errs = [next((float(r["accuracy_std"]) for r in rows if r["features"] == fs and r["classifier"] == n), np.nan)
                for n in names]
        ax.bar(np.arange(len(names)) + i * width, vals, width, yerr=errs, label=f"{fs} features")
    base = [float(r["majority_baseline"]) for r in rows]
    ax.axhline(np.mean(base), color="k", ls=":", label="all background")
    paper = {"random_forest": 0.9675, "decision_tree": 0.9634, "mlp": 0.902}
    for j, n in enumerate(names):
        if n in paper:
            ax.plot(j + 0.4 - width / 2, paper[n], "r*", ms=10, label="paper" if j == 0 else None)
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names)
    ax.set_ylim(min(0.8, np.nanmin(base) - 0.02), 1.0)
    ax.set_ylabel("10-fold CV accuracy")
    ax.legend(fontsize=8)
    path = save_figure(fig, Path(results_dir) / "table3.png")
    return [path]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="tiny run for the test suite")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_table3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeats", type=int, default=None, help="repetitions (default 10; quick 2)")
    p.add_argument("--folds", type=int, default=None, help="folds (default 10; quick 3)")
    p.add_argument("--block", type=int, default=20, help="consecutive scans kept in one fold (default 20)")
    p.add_argument("--neg-ratio", type=float, default=9.2, help="background clusters per leg (0: all; default the paper's 9.2)")
    p.add_argument("--features", nargs="+", default=None, help="feature sets (default: paper leg_tracker)")
    p.add_argument("--other-repeats", type=int, default=1, help="repetitions for the feature sets after the first (default 1)")
    p.add_argument("--mlp-repeats", type=int, default=2, help="repetitions of the (slow) MLP (default 2)")
    p.add_argument("--jobs", type=int, default=1, help="parallel worker processes (joblib; default 1)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out = args.out or results_root() / "laser_table3"
    repeats = args.repeats or (2 if args.quick else 10)
    folds = args.folds or (3 if args.quick else 10)
    sets = args.features or (["paper"] if args.quick else ["paper", "leg_tracker"])
    warnings.filterwarnings("ignore", category=ConvergenceWarning)
    run(out, args.quick, args.seed, repeats, folds, args.block, args.neg_ratio, sets, args.other_repeats, args.mlp_repeats, args.jobs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
