"""Figs. 9-10 of the laser paper: precision-recall curves and max F1 (Eq. 7), across data sources.

The paper compared its random forest (F1 0.939) with Spinello and Siegwart's AdaBoost of 50
stumps (max F1 0.776 trained on the original data, 0.908 trained on the paper's data), on
the paper's test set. Here both are trained on one source and tested on each:

* real: the leg_tracker bags, split by recording (train: positive 1-4 + negative_2 left and
  right; test: positive 6, 7 + negative_2 rear);
* sim: simulated rooms with people walking in front of a static 768-beam scanner
  (:mod:`lsn.studies.laser_sim` with its defaults: leg-height clutter, scanner height drawn per
  sequence), split by sequence (2/3 train, 1/3 test); true per-beam labels.

Pairs: real->real, sim->real, real->sim, sim->sim. Classifiers: the random forest on the
paper's features and on the leg_tracker features, and AdaBoost (50 stumps) on the Arras
features (Spinello's detector uses that family).

Writes results/laser_sources/ (or --out): maxf1.csv, pr_curves.csv, config.json, pr_curves.png, and
the realism of the simulated clusters: features.csv (median and quartiles of each feature per
source, class and range bin) and realism_ks.csv (Kolmogorov-Smirnov distance real vs sim).

    python experiments/laser_sources.py            # the full study
    python experiments/laser_sources.py --quick    # small data, few trees (the test)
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
from lsn.laser.data import ClusterSet
from lsn.laser.features import FeatureConfig, feature_names
from lsn.laser.segmentation import PAPER_SEGMENTATION, SegmentationConfig
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.laser_evaluation import binary_scores, real_train_test_clusters
from lsn.studies.laser_sim import SimRecordingConfig, cluster_sets, simulate

logger = logging.getLogger("laser_sources")

PAPER = {"random_forest_f1": 0.939, "adaboost_trained_on_original_max_f1": 0.776, "adaboost_trained_on_paper_data_max_f1": 0.908}


def models(quick: bool) -> dict[str, tuple[str, ClassifierConfig]]:
    trees = 10 if quick else 100
    return {
        "rf_paper": ("paper", ClassifierConfig(n_estimators=trees, min_samples_leaf=1, class_weight="none")),
        "rf_leg_tracker": ("leg_tracker", ClassifierConfig(n_estimators=trees, min_samples_leaf=5, class_weight="balanced")),
        "adaboost_arras": ("arras", ClassifierConfig(kind="adaboost", adaboost_stumps=50)),
    }


def _columns(cs: ClusterSet, set_name: str) -> np.ndarray:
    names = feature_names(set_name)
    return cs.X[:, [cs.feature_names.index(n) for n in names]]


def load_sim(seg: SegmentationConfig, cfg: SimRecordingConfig) -> tuple[ClusterSet, ClusterSet]:
    recs = simulate(cfg)
    n_train = max(1, (2 * len(recs)) // 3)
    feat = FeatureConfig(set="all")
    return cluster_sets(recs[:n_train], seg, feat), cluster_sets(recs[n_train:], seg, feat)


REALISM_FEATURES = ("n_points", "width", "depth", "radius", "circularity", "linearity", "mean_angular_diff",
                    "boundary_regularity", "jump_prev", "jump_next", "occluded_left", "std")
RANGE_BINS = (0.5, 1.5, 3.0, 5.0, 11.0)


def realism_rows(data: dict[str, tuple[ClusterSet, ClusterSet]]) -> tuple[list[dict], list[dict]]:
    """Feature distributions of real and simulated legs and background (training clusters of each source).

    Returns per (source, class, range bin, feature) the median and quartiles, and per (class,
    feature) the Kolmogorov-Smirnov distance between real and simulated clusters at 0.5-5 m
    (0: the same distribution, 1: disjoint).
    """
    from scipy.stats import ks_2samp

    dist = {k: tr.X[:, tr.feature_names.index("distance")] for k, (tr, _) in data.items()}
    rows, ks = [], []
    for cls, lab in (("leg", 1), ("background", 0)):
        for f in REALISM_FEATURES:
            for src, (tr, _) in data.items():
                j = tr.feature_names.index(f)
                for lo, hi in zip(RANGE_BINS[:-1], RANGE_BINS[1:]):
                    m = (tr.y == lab) & (dist[src] >= lo) & (dist[src] < hi)
                    if m.sum() >= 5:
                        q = np.percentile(tr.X[m, j], [25, 50, 75])
                        rows.append({"source": src, "class": cls, "range_lo": lo, "range_hi": hi, "feature": f,
                                     "n": int(m.sum()), "q25": q[0], "median": q[1], "q75": q[2]})
            sel = {src: tr.X[(tr.y == lab) & (dist[src] >= 0.5) & (dist[src] < 5.0), tr.feature_names.index(f)]
                   for src, (tr, _) in data.items()}
            ks.append({"class": cls, "feature": f, "ks_real_vs_sim": float(ks_2samp(sel["real"], sel["sim"]).statistic),
                       "median_real": float(np.median(sel["real"])), "median_sim": float(np.median(sel["sim"]))})
    return rows, ks


def main_run(out: Path, quick: bool, seed: int, sim_cfg: SimRecordingConfig) -> dict:
    seg = PAPER_SEGMENTATION  # the paper's 0.13 m jumps, 3 points
    t0 = time.perf_counter()
    data = {}
    data["real"] = real_train_test_clusters(seg, quick)
    data["sim"] = load_sim(seg, sim_cfg)
    for k, (tr, te) in data.items():
        logger.info("%s: train %d clusters (%d legs), test %d (%d legs)", k, len(tr), tr.y.sum(), len(te), te.y.sum())
    rows, curves = [], []
    for name, (fs, ccfg) in models(quick).items():
        for src in ("real", "sim"):
            tr = data[src][0]
            clf = LegClassifier(ccfg, random_state=seed).fit(_columns(tr, fs), tr.y)
            for dst in ("real", "sim"):
                te = data[dst][1]
                s = clf.decision_scores(_columns(te, fs))
                b = binary_scores(te.y, s, 0.5)
                c = pr_curve(te.y, s)
                rows.append({"model": name, "features": fs, "classifier": ccfg.kind, "train": src, "test": dst,
                             "max_f1": c["max_f1"], "max_f1_threshold": c["max_f1_threshold"], "f1_at_0.5": b["f1"],
                             "precision_at_0.5": b["precision"], "recall_at_0.5": b["recall"],
                             "accuracy_at_0.5": b["accuracy"], "test_clusters": b["n"], "test_legs": b["positives"]})
                step = max(1, len(c["recall"]) // 400)  # keep the curve files small
                curves += [{"model": name, "train": src, "test": dst, "recall": r, "precision": p}
                           for r, p in zip(c["recall"][::step], c["precision"][::step])]
                logger.info("%s %s->%s: max F1 %.3f", name, src, dst, c["max_f1"])
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "maxf1.csv", rows)
    write_csv(out / "pr_curves.csv", curves)
    feat_rows, ks_rows = realism_rows(data)
    write_csv(out / "features.csv", feat_rows)
    write_csv(out / "realism_ks.csv", ks_rows)
    write_json(out / "paper.json", PAPER)
    write_run_config(out, {"quick": quick, "seed": seed, "segmentation": to_dict(seg), "simulation": to_dict(sim_cfg),
                           "models": {k: {"features": v[0], "classifier": to_dict(v[1])} for k, v in models(quick).items()},
                           "sources": {k: {"train": v[0].stats, "test": v[1].stats} for k, v in data.items()},
                           "seconds": time.perf_counter() - t0})
    plot(out)
    return {"rows": rows}


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()

    rows = read_csv(Path(results_dir) / "pr_curves.csv")
    best = {(r["model"], r["train"], r["test"]): float(r["max_f1"]) for r in read_csv(Path(results_dir) / "maxf1.csv")}
    pairs = [("real", "real"), ("sim", "real"), ("real", "sim"), ("sim", "sim")]
    fig, axes = plt.subplots(1, 4, figsize=(16, 4), sharey=True)
    for ax, (src, dst) in zip(axes, pairs):
        for model in dict.fromkeys(r["model"] for r in rows):
            sel = [r for r in rows if r["model"] == model and r["train"] == src and r["test"] == dst]
            ax.plot([float(r["recall"]) for r in sel], [float(r["precision"]) for r in sel],
                    label=f"{model} (max F1 {best[(model, src, dst)]:.3f})")
        ax.set_title(f"trained on {src}, tested on {dst}")
        ax.set_xlabel("recall")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=7, loc="lower left")
    axes[0].set_ylabel("precision")
    path = save_figure(fig, Path(results_dir) / "pr_curves.png", dpi=110)
    return [path]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="tiny run for the test suite")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_sources)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sequences", type=int, default=None, help="simulated sequences (default 18; quick 3)")
    p.add_argument("--frames", type=int, default=None, help="scans per simulated sequence (default 40; quick 5)")
    p.add_argument("--previous-sim", action="store_true",
                   help="the simulation before the realism fixes (footprint-mean scanner with 4 mm noise, no "
                        "leg-height clutter, scanner at 0.25 m); default folder results/laser_sources/previous_sim")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out = args.out or results_root() / "laser_sources" / ("previous_sim" if args.previous_sim else "")
    extra = {"scanner": "leg_tracker_footprint", "clutter_per_m2": 0.0, "mount_height_range": (0.0, 0.0)} \
        if args.previous_sim else {}
    sim_cfg = SimRecordingConfig(n_sequences=args.sequences or (3 if args.quick else 18),
                                 n_frames=args.frames or (5 if args.quick else 40), seed=args.seed, **extra)
    main_run(out, args.quick, args.seed, sim_cfg)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
