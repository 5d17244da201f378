"""Figs. 9 and 10 of the laser paper, and the class ratio behind its Table 4 F1.

The paper compared its random forest with Spinello and Siegwart's AdaBoost of 50 stumps on its
test set (696 legs, 7,554 background clusters): trained on Spinello's original data (another
environment) the AdaBoost reached max F1 0.776 (Fig. 9, Eq. 7), trained on the paper's own
training set 0.908 (Fig. 10); the forest's F1 was 0.939 (Table 4, a class-weighted average).

Here, on the real leg_tracker bags split by recording (train: positive 1-4 + negative_2 left and
right; test: positive 6, 7 + negative_2 rear):

* Fig. 9: AdaBoost (50 stumps, Arras features, the family of Spinello's detector) trained on
  another source: simulated rooms (:mod:`lsn.studies.laser_sim` defaults, true labels), tested
  on the real test bags.
* Fig. 10: the same AdaBoost trained on the real training bags, beside the random forest
  (leg_tracker features, class-balanced weights) and the forest on the paper's three features.

Each curve is drawn twice: at our test's class ratio (1 leg in 45 clusters) and at the paper's
(1 in 11.9: the false positives weighted by 7554/696 legs-worth of background per leg; the
expected precision of a test set with the background drawn down to that ratio). The table also
gives F1 at the 0.5 threshold for the leg class and as Weka's class-weighted average, at both
ratios: the two differences that separate our F1 from the paper's 0.939.

Writes results/laser_figs/ (or --out): maxf1.csv, pr_curves.csv, fig9.png, fig10.png,
paper.json, config.json.

    python experiments/laser_figs.py            # the full study (a few minutes with the caches warm)
    python experiments/laser_figs.py --quick    # two small bags, 3 simulated sequences, few trees (the test)
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from lsn.config import to_dict
from lsn.laser.classifiers import ClassifierConfig, LegClassifier
from lsn.laser.data import ClusterSet, cached_cluster_set
from lsn.laser.features import FeatureConfig, feature_names
from lsn.laser.segmentation import PAPER_SEGMENTATION, SegmentationConfig
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.laser_evaluation import real_train_test_clusters
from lsn.studies.laser_sim import SimRecordingConfig, cluster_sets, simulate

logger = logging.getLogger("laser_figs")

PAPER = {
    "fig9_adaboost_trained_on_original_max_f1": 0.776,
    "fig10_adaboost_trained_on_paper_data_max_f1": 0.908,
    "table4_random_forest_test_f1_weighted": 0.939,
    "test_legs": 696,
    "test_background": 7554,
}
PAPER_RATIO = PAPER["test_background"] / PAPER["test_legs"]  # background clusters per leg in the paper's test set


def models(quick: bool) -> dict[str, tuple[str, ClassifierConfig]]:
    """Name -> (feature set, classifier) of the curves drawn."""
    trees = 10 if quick else 100
    return {
        "adaboost_arras": ("arras", ClassifierConfig(kind="adaboost", adaboost_stumps=50)),
        "rf_leg_tracker": ("leg_tracker", ClassifierConfig(n_estimators=trees, min_samples_leaf=5, class_weight="balanced")),
        "rf_paper": ("paper", ClassifierConfig(n_estimators=trees, min_samples_leaf=1, class_weight="none")),
    }


def weighted_pr_curve(y: np.ndarray, scores: np.ndarray, neg_weight: float) -> dict[str, np.ndarray | float]:
    """Precision-recall over every threshold with each background cluster counted ``neg_weight`` times.

    ``neg_weight`` < 1 is the expected precision of a test set whose background is drawn down at
    random by that factor (recall does not change). Returns ``precision``, ``recall``,
    ``thresholds`` (decreasing), ``max_f1`` and ``max_f1_threshold``.
    """
    y = np.asarray(y).astype(bool)
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    s, t = np.asarray(scores, dtype=np.float64)[order], y[order]
    last = np.r_[np.nonzero(np.diff(s))[0], len(s) - 1]  # thresholds "score >= s"
    tp = np.cumsum(t)[last].astype(np.float64)
    fp = np.cumsum(~t)[last] * neg_weight
    precision = tp / np.maximum(tp + fp, 1e-12)
    recall = tp / max(t.sum(), 1)
    f1 = np.where(precision + recall > 0, 2 * precision * recall / np.maximum(precision + recall, 1e-12), 0.0)
    best = int(np.argmax(f1))
    return {"precision": precision, "recall": recall, "thresholds": s[last], "max_f1": float(f1[best]),
            "max_f1_threshold": float(s[last][best])}


def scores_at(y: np.ndarray, scores: np.ndarray, threshold: float, neg_weight: float) -> dict[str, float]:
    """Leg-class precision, recall, F1 and Weka's class-weighted F1 at ``threshold``, background weighted."""
    y = np.asarray(y).astype(bool)
    pred = np.asarray(scores) >= threshold
    tp, fn = float(np.sum(pred & y)), float(np.sum(~pred & y))
    fp, tn = neg_weight * float(np.sum(pred & ~y)), neg_weight * float(np.sum(~pred & ~y))

    def f1(tp_: float, fp_: float, fn_: float) -> tuple[float, float, float]:
        p = tp_ / (tp_ + fp_) if tp_ + fp_ else 0.0
        r = tp_ / (tp_ + fn_) if tp_ + fn_ else 0.0
        return p, r, (2 * p * r / (p + r) if p + r else 0.0)

    p_leg, r_leg, f_leg = f1(tp, fp, fn)
    f_bg = f1(tn, fn, fp)[2]
    n_leg, n_bg = tp + fn, tn + fp
    return {"accuracy": (tp + tn) / (n_leg + n_bg), "leg_precision": p_leg, "leg_recall": r_leg, "leg_f1": f_leg,
            "weighted_f1": (n_leg * f_leg + n_bg * f_bg) / (n_leg + n_bg)}


def load_sim_train(seg: SegmentationConfig, cfg: SimRecordingConfig) -> ClusterSet:
    """Clusters of the simulated recordings (all features, true labels), cached on disk."""
    feat = FeatureConfig(set="all")
    what = {"study": "laser_figs.sim", "simulation": to_dict(cfg), "segmentation": to_dict(seg), "features": to_dict(feat)}
    return cached_cluster_set(what, lambda: cluster_sets(simulate(cfg), seg, feat))


def _columns(cs: ClusterSet, set_name: str) -> np.ndarray:
    return cs.X[:, [cs.feature_names.index(n) for n in feature_names(set_name)]]


def run(out: Path, quick: bool, seed: int, sim_cfg: SimRecordingConfig) -> dict:
    seg = PAPER_SEGMENTATION  # the paper's 0.13 m jumps, 3 points
    t0 = time.perf_counter()
    train, test = real_train_test_clusters(seg, quick)
    sim = load_sim_train(seg, sim_cfg)
    n_leg, n_bg = int(test.y.sum()), int((test.y == 0).sum())
    ratios = {"ours": 1.0, "paper": min(1.0, PAPER_RATIO * n_leg / n_bg)}
    logger.info("real train %d (%d legs), test %d (%d legs), sim train %d (%d legs)", len(train), train.y.sum(),
                len(test), n_leg, len(sim), sim.y.sum())
    runs = [("fig9", "adaboost_arras", "sim"), ("fig10", "adaboost_arras", "real"),
            ("fig10", "rf_leg_tracker", "real"), ("fig10", "rf_paper", "real")]
    rows, curves = [], []
    for fig, name, src in runs:
        fs, ccfg = models(quick)[name]
        tr = sim if src == "sim" else train
        clf = LegClassifier(ccfg, random_state=seed).fit(_columns(tr, fs), tr.y)
        s = clf.decision_scores(_columns(test, fs))
        for ratio_name, w in ratios.items():
            c = weighted_pr_curve(test.y, s, w)
            at = scores_at(test.y, s, 0.5, w)
            rows.append({"figure": fig, "model": name, "features": fs, "train": src, "test": "real",
                         "class_ratio": ratio_name, "background_per_leg": w * n_bg / n_leg, "max_f1": c["max_f1"],
                         "max_f1_threshold": c["max_f1_threshold"], **{f"{k}_at_0.5": v for k, v in at.items()},
                         "test_legs": n_leg, "test_background": n_bg})
            step = max(1, len(c["recall"]) // 400)  # keep the curve file small
            curves += [{"figure": fig, "model": name, "train": src, "class_ratio": ratio_name, "recall": r, "precision": p}
                       for r, p in zip(c["recall"][::step], c["precision"][::step])]
            logger.info("%s %s (%s, %s ratio): max F1 %.3f, F1 at 0.5 leg %.3f weighted %.3f", fig, name, src,
                        ratio_name, c["max_f1"], at["leg_f1"], at["weighted_f1"])
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "maxf1.csv", rows)
    write_csv(out / "pr_curves.csv", curves)
    write_json(out / "paper.json", PAPER)
    write_run_config(out, {"quick": quick, "seed": seed, "segmentation": to_dict(seg), "simulation": to_dict(sim_cfg),
                           "models": {k: {"features": v[0], "classifier": to_dict(v[1])} for k, v in models(quick).items()},
                           "paper_background_per_leg": PAPER_RATIO,
                           "sources": {"real_train": train.stats, "real_test": test.stats, "sim_train": sim.stats},
                           "seconds": time.perf_counter() - t0})
    plot(out)
    return {"rows": rows}


def plot(results_dir: Path) -> list[Path]:
    """fig9.png and fig10.png from pr_curves.csv and maxf1.csv (``lsn plot results/laser_figs``)."""
    plt = pyplot()
    results_dir = Path(results_dir)
    curves = read_csv(results_dir / "pr_curves.csv")
    best = {(r["figure"], r["model"], r["class_ratio"]): float(r["max_f1"]) for r in read_csv(results_dir / "maxf1.csv")}
    titles = {"fig9": ("Fig. 9: AdaBoost trained on other data (simulation), real test bags",
                       PAPER["fig9_adaboost_trained_on_original_max_f1"]),
              "fig10": ("Fig. 10: trained on the real training bags, real test bags",
                        PAPER["fig10_adaboost_trained_on_paper_data_max_f1"])}
    paths = []
    for fig_name, (title, paper_f1) in titles.items():
        fig, ax = plt.subplots(figsize=(6.5, 5))
        for i, model in enumerate(dict.fromkeys(r["model"] for r in curves if r["figure"] == fig_name)):
            for ratio, ls in (("ours", "-"), ("paper", "--")):
                sel = [r for r in curves if r["figure"] == fig_name and r["model"] == model and r["class_ratio"] == ratio]
                label = f"{model}, {'our' if ratio == 'ours' else 'the paper’s'} class ratio (max F1 " \
                        f"{best[(fig_name, model, ratio)]:.3f})"
                ax.plot([float(r["recall"]) for r in sel], [float(r["precision"]) for r in sel], ls, color=f"C{i}",
                        label=label)
        f = np.linspace(0.05, 1, 200)  # the paper's max F1 as an iso-F1 line: p = F r / (2 r - F)
        r_iso = f[2 * f - paper_f1 > 0]
        ax.plot(r_iso, paper_f1 * r_iso / (2 * r_iso - paper_f1), "k:", lw=1,
                label=f"paper's AdaBoost max F1 {paper_f1} (iso-F1 line)")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("recall")
        ax.set_ylabel("precision")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=6.5, loc="best")
        paths.append(save_figure(fig, results_dir / f"{fig_name}.png", dpi=110))
    return paths


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="tiny run for the test suite")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_figs)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sequences", type=int, default=None, help="simulated training sequences (default 12; quick 3)")
    p.add_argument("--frames", type=int, default=None, help="scans per simulated sequence (default 40; quick 5)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out = args.out or results_root() / "laser_figs"
    sim_cfg = SimRecordingConfig(n_sequences=args.sequences or (3 if args.quick else 12),
                                 n_frames=args.frames or (5 if args.quick else 40), seed=args.seed)
    run(out, args.quick, args.seed, sim_cfg)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
