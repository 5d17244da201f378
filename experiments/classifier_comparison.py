"""Random forest against AdaBoost and an SVM, and the forest with and without the additional features.

The LSN paper (Section 2.3) compared AdaBoost, an SVM and random forests on data sets from
different environments and found the forest best on every one. Here, on the same cluster
features and the same folds (10-fold, grouped by frame, negatives drawn down to 2 per
positive), four simulated data sets:

* ``training``: frames of the detector's own training generator (lsn.studies.rgbd_training) with a
  seed the shipped model was not trained on;
* ``rooms_no_occlusion``, ``rooms_occlusion_50``, ``rooms_occlusion_70``: the 25 cm clusters of
  the slice-height study (furnished lsn.sim.rooms rooms, one person, a cupboard hiding 0/50/70 %;
  reused from its cache when it ran first).

Classifiers: the detector's forest (lsn.rgbd.forest settings: 60 trees, depth 14, balanced), AdaBoost
(100 stumps), an RBF SVM (standardised features, C=10, balanced); each on the base descriptor
(normal histograms + width + depth) and with the additional statistical features.

Writes results/classifier_comparison/ (or --out): comparison.csv (mean/std over folds),
folds.csv, config.json, comparison.png.

    lsn experiment classifier_comparison [--jobs 2] [--quick]
    lsn plot results/classifier_comparison
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from lsn.studies import rgbd
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_run_config
from lsn.studies.runner import StudyRunner, add_arguments

CLASSIFIERS = ("random_forest", "adaboost", "svm")
FULL_HEIGHTS = tuple(round(0.10 + 0.05 * k, 2) for k in range(19))  # the slice-height study's jobs (cache hits)


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="lsn experiment classifier_comparison", description=__doc__.splitlines()[0])
    add_arguments(p)
    p.add_argument("--training-frames", type=int, default=None, help="frames of the training-kind set (full 150, quick 9)")
    p.add_argument("--room-frames", type=int, default=None,
                   help="frames per occlusion level of the room sets (full 80 as slice_height, quick 0: none)")
    p.add_argument("--room-chunk", type=int, default=10, help="frames per room-set job (as slice_height's --chunk)")
    p.add_argument("--folds", type=int, default=None, help="cross-validation folds (full 10, quick 3)")
    p.add_argument("--neg-ratio", type=float, default=2.0, help="negatives kept per positive (0: all)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    n_train = args.training_frames or (9 if args.quick else 150)
    n_rooms = args.room_frames if args.room_frames is not None else (0 if args.quick else 80)
    folds = args.folds or (3 if args.quick else 10)
    out = Path(args.out) if args.out else results_root() / "classifier_comparison"
    t0 = time.perf_counter()
    base = rgbd.base_columns()
    with StudyRunner.from_args(args) as runner:
        datasets = {"training": runner.map(rgbd.training_features, [(n_train, args.seed + 100)], desc="training set")[0]}
        if n_rooms:
            chunk = args.room_chunk
            jobs = [(lv, c, min(chunk, n_rooms - c * chunk), FULL_HEIGHTS, args.seed, 0.01)
                    for lv in rgbd.OCCLUSION_LEVELS for c in range(-(-n_rooms // chunk))]
            parts = runner.map(rgbd.slice_features, jobs, desc="room sets")
            for lv in rgbd.OCCLUSION_LEVELS:
                mine = [p[0.25] for (job_lv, *_), p in zip(jobs, parts) if job_lv == lv and len(p[0.25][1])]
                name = "rooms_no_occlusion" if lv == 0 else f"rooms_occlusion_{int(round(lv * 100))}"
                datasets[name] = tuple(np.concatenate([m[i] for m in mine]) for i in range(3))
        cv_jobs = [(name, x, y, g, folds, args.seed, clf, cols, args.neg_ratio)
                   for name, (x, y, g) in datasets.items() for clf in CLASSIFIERS for cols in (None, base)]
        fold_rows = [r for rows in runner.map(rgbd.compare_classifiers, cv_jobs, desc="classifiers") for r in rows]
    elapsed = time.perf_counter() - t0
    rows = []
    for name, (_x, y, _) in datasets.items():
        for clf in CLASSIFIERS:
            for feats in ("base", "base+extra"):
                f = [r for r in fold_rows if r["dataset"] == name and r["classifier"] == clf and r["features"] == feats]
                be = 100 * np.array([r["balanced_error"] for r in f])
                e = 100 * np.array([r["error"] for r in f])
                rows.append({"dataset": name, "classifier": clf, "features": feats, "n_clusters": int(len(y)),
                             "n_positive": int((y == 1).sum()), "balanced_error_pct": float(be.mean()),
                             "balanced_error_std": float(be.std(ddof=1)) if len(be) > 1 else 0.0,
                             "error_pct": float(e.mean()), "folds": len(f)})
    write_csv(out / "comparison.csv", rows)
    write_csv(out / "folds.csv", fold_rows)
    write_run_config(out, {"study": "classifier_comparison", "quick": args.quick, "training_frames": n_train,
                           "training_seed": args.seed + 100, "room_frames_per_level": n_rooms, "room_slice_height": 0.25,
                           "folds": folds, "neg_ratio": args.neg_ratio, "seed": args.seed,
                           "classifiers": {"random_forest": "60 trees, depth 14, min leaf 2, sqrt features, balanced",
                                           "adaboost": "100 decision stumps (SAMME)",
                                           "svm": "RBF, C=10, gamma=scale, standardised, balanced"},
                           "jobs": args.jobs, "backend": args.backend, "seconds": round(elapsed, 1)})
    plot(out)
    return 0


def plot(results_dir: Path) -> list[Path]:
    """Redraw comparison.png from comparison.csv."""
    plt = pyplot()

    results_dir = Path(results_dir)
    rows = read_csv(results_dir / "comparison.csv")
    names = list(dict.fromkeys(r["dataset"] for r in rows))
    bars = [(c, f) for c in CLASSIFIERS for f in ("base", "base+extra")]
    fig, ax = plt.subplots(figsize=(9, 4))
    w = 0.8 / len(bars)
    x = np.arange(len(names))
    for i, (c, f) in enumerate(bars):
        v = [next(float(r["balanced_error_pct"]) for r in rows if r["dataset"] == n and r["classifier"] == c
                  and r["features"] == f) for n in names]
        s = [next(float(r["balanced_error_std"]) for r in rows if r["dataset"] == n and r["classifier"] == c
                  and r["features"] == f) for n in names]
        ax.bar(x + (i - len(bars) / 2 + 0.5) * w, v, w, yerr=s, capsize=2, label=f"{c} ({f})",
               hatch="//" if f == "base" else None, alpha=0.9)
    ax.set_xticks(x, [n.replace("_", " ") for n in names], fontsize=8)
    ax.set_ylabel("10-fold CV balanced error (%)")
    ax.set_title("Classifiers on the same cluster features")
    ax.legend(fontsize=7, ncol=3)
    path = save_figure(fig, results_dir / "comparison.png")
    return [path]


if __name__ == "__main__":
    raise SystemExit(main())
