"""Slice height versus classification error under occlusion (the LSN paper's Objective 1, Fig. 5).

Simulated frames of furnished people-free rooms (office, laboratory, living room, corridor,
entrance) with one standing or walking person 2-4.5 m in front of a still robot camera; for
the 50 % and 70 % levels a cupboard rising from the floor hides that fraction of the person
(:func:`lsn.sim.occlusion.occlude_person`; the same rooms, people and poses at every level),
plus 1 cm Gaussian noise on every point. ``--setup apart`` (the default) stands the cupboard
25-60 cm in front of the person, ``--setup contact`` 0-5 cm in front of the body, against it as
in the paper's Fig. 3, so that tall slices cut clusters holding both. ``--background office``
renders person and cupboard into the real people-free Kinect cloud of that scene instead of a
simulated room (:mod:`lsn.sim.composite`). At every slice height the frames are re-segmented
(the clusters and so the features depend on it) and every cluster is labelled person when at
least half its points lie on the person (``--labels majority``, the default) or when any point
does (``--labels any``: the paper's positives are the clusters cut from the person, whatever else
they hold); mixed person/cupboard clusters are kept and counted (``n_mixed``). Error: 10-fold cross-validation of the random forest, folds grouped by
frame, negatives drawn down to 2 per positive; the plotted error is the balanced error (mean of
miss rate and false-alarm rate), the plain error is in the tables too.

Writes results/slice_height/ (or --out): errors.csv (per height and level: mean and std over
folds), folds.csv, summary.json (minimum of the average beside the paper's), config.json,
slice_height.png.

    lsn experiment slice_height [--jobs 2] [--backend dask] [--quick] [--setup contact --labels any]
                                [--background office] [--out DIR]
    lsn plot results/slice_height
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from lsn.studies import rgbd
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.runner import StudyRunner, add_arguments

log = logging.getLogger("slice_height")

PAPER = {"min_slice_height_m": 0.25, "min_average_error_pct": 15.49, "no_occlusion_above_50cm_pct": 15.0}
LEVEL_NAMES = {0.0: "no occlusion", 0.5: "50 % occlusion", 0.7: "70 % occlusion"}


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="lsn experiment slice_height", description=__doc__.splitlines()[0])
    add_arguments(p)
    p.add_argument("--frames", type=int, default=None, help="frames per occlusion level (full 80, quick 6)")
    p.add_argument("--chunk", type=int, default=None, help="frames per job (full 10, quick 3)")
    p.add_argument("--folds", type=int, default=None, help="cross-validation folds (full 10, quick 3)")
    p.add_argument("--trees", type=int, default=None, help="trees of the forest (full 60 as shipped, quick 10)")
    p.add_argument("--neg-ratio", type=float, default=2.0, help="negatives kept per positive (0: all)")
    p.add_argument("--heights", type=float, nargs="+", default=None, metavar="M",
                   help="slice heights (m; full 0.10-1.00 every 0.05, quick 0.25 1.0)")
    p.add_argument("--noise", type=float, default=0.01, help="Gaussian noise added to every simulated point (m)")
    p.add_argument("--setup", choices=tuple(rgbd.OCCLUDER_SETUPS), default="apart",
                   help="cupboard 25-60 cm in front of the person (apart) or 0-5 cm, against the body (contact)")
    p.add_argument("--labels", choices=rgbd.LABEL_RULES, default="majority",
                   help="a cluster is a person when half its points are (majority) or any point is (any)")
    p.add_argument("--background", default="", metavar="SCENE",
                   help="render person and cupboard into a real people-free Kinect scene (office) instead of "
                        "simulated rooms")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    quick = args.quick
    heights = (tuple(round(h, 3) for h in args.heights) if args.heights else (0.25, 1.0) if quick
               else tuple(round(0.10 + 0.05 * k, 2) for k in range(19)))
    frames = args.frames or (6 if quick else 80)
    chunk = args.chunk or (3 if quick else 10)
    folds = args.folds or (3 if quick else 10)
    trees = args.trees or (10 if quick else 60)
    out = Path(args.out) if args.out else results_root() / "slice_height"
    levels = rgbd.OCCLUSION_LEVELS
    n_chunks = max(1, -(-frames // chunk))
    t0 = time.perf_counter()
    with StudyRunner.from_args(args) as runner:
        # no cupboard at level 0: its frames are those of every setup (one cache entry for all)
        jobs = [(lv, c, min(chunk, frames - c * chunk), heights, args.seed, args.noise,
                 args.setup if lv > 0 else "apart", args.labels, args.background)
                for lv in levels for c in range(n_chunks)]
        parts = runner.map(rgbd.slice_features, jobs, desc="segmenting")
        t_seg = time.perf_counter() - t0
        cv_jobs = []
        for lv in levels:
            mine = [p for (job_lv, *_), p in zip(jobs, parts) if job_lv == lv]
            for h in heights:
                cv_jobs.append((lv, h, [m[h] for m in mine], folds, args.seed, trees, args.neg_ratio))
        fold_rows = [r for rows in runner.map(rgbd.slice_cv, cv_jobs, desc="cross-validating") for r in rows]
    elapsed = time.perf_counter() - t0
    rows = []
    for lv in levels:
        for h in heights:
            f = [r for r in fold_rows if r["occlusion"] == lv and r["slice_height"] == h]
            be = np.array([r["balanced_error"] for r in f]) * 100
            e = np.array([r["error"] for r in f]) * 100
            rows.append({"slice_height": h, "occlusion": lv, "balanced_error_pct": float(be.mean()),
                         "balanced_error_std": float(be.std(ddof=1)) if len(be) > 1 else 0.0,
                         "error_pct": float(e.mean()), "error_std": float(e.std(ddof=1)) if len(e) > 1 else 0.0,
                         "folds": len(f), "n_clusters": f[0]["n_clusters"], "n_positive": f[0]["n_positive"],
                         "n_mixed": f[0]["n_mixed"], "n_mixed_positive": f[0]["n_mixed_positive"]})
    write_csv(out / "errors.csv", rows)
    write_csv(out / "folds.csv", fold_rows)
    summary = summarise(rows)
    summary.update({"seconds": round(elapsed, 1), "seconds_segmenting": round(t_seg, 1), "paper": PAPER})
    write_json(out / "summary.json", summary)
    write_run_config(out, {"study": "slice_height", "quick": quick, "heights": heights, "levels": levels,
                           "frames_per_level": frames, "frames_per_job": chunk, "folds": folds, "trees": trees,
                           "neg_ratio": args.neg_ratio, "noise_m": args.noise, "setup": args.setup,
                           "occluder": rgbd.OCCLUDER_SETUPS[args.setup], "labels": args.labels,
                           "background": args.background or None, "seed": args.seed,
                           "jobs": args.jobs, "backend": args.backend,
                           "cache": None if runner.cache is None else str(runner.cache)})
    plot(out)
    log.info("slice height study: %.0f s, minimum %s", elapsed, summary["minimum"])
    return 0


def summarise(rows: list[dict]) -> dict:
    """Average over levels per height, its minimum, and the error at the largest height per level."""
    heights = sorted({float(r["slice_height"]) for r in rows})
    levels = sorted({float(r["occlusion"]) for r in rows})

    def err(h: float, lv: float) -> float:
        return next(float(r["balanced_error_pct"]) for r in rows
                    if float(r["slice_height"]) == h and float(r["occlusion"]) == lv)

    avg = {h: float(np.mean([err(h, lv) for lv in levels])) for h in heights}
    h_min = min(avg, key=avg.get)
    return {"average_pct": avg, "minimum": {"slice_height_m": h_min, "average_error_pct": avg[h_min]},
            "at_largest_height_pct": {str(lv): err(heights[-1], lv) for lv in levels},
            "at_smallest_height_pct": {str(lv): err(heights[0], lv) for lv in levels}}


def plot(results_dir: Path) -> list[Path]:
    """Redraw slice_height.png from errors.csv."""
    plt = pyplot()

    results_dir = Path(results_dir)
    rows = [{k: float(v) for k, v in r.items()} for r in read_csv(results_dir / "errors.csv")]
    summary = summarise(rows)
    heights = sorted({r["slice_height"] for r in rows})
    fig, ax = plt.subplots(figsize=(7, 5.2))
    for lv in sorted({r["occlusion"] for r in rows}):
        rr = sorted((r for r in rows if r["occlusion"] == lv), key=lambda r: r["slice_height"])
        x = np.array([r["slice_height"] for r in rr]) * 100
        y = np.array([r["balanced_error_pct"] for r in rr])
        s = np.array([r["balanced_error_std"] for r in rr])
        (line,) = ax.plot(x, y, marker="o", ms=3, label=LEVEL_NAMES.get(lv, f"{lv:.0%} occlusion"))
        ax.fill_between(x, y - s, y + s, color=line.get_color(), alpha=0.12)
    avg = summary["average_pct"]
    ax.plot(np.array(heights) * 100, [avg[h] for h in heights], "k--", lw=2, label="average")
    m = summary["minimum"]
    ax.plot(m["slice_height_m"] * 100, m["average_error_pct"], "r*", ms=14,
            label=f"minimum {m['average_error_pct']:.2f} % at {m['slice_height_m'] * 100:.0f} cm")
    ax.plot(PAPER["min_slice_height_m"] * 100, PAPER["min_average_error_pct"], "bx", ms=10,
            label="paper: 15.49 % at 25 cm")
    ax.set_xlabel("slice height (cm)")
    ax.set_ylabel("10-fold CV balanced error (%)")
    ax.set_title("Classification error vs slice height (band: 1 std over folds)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)  # below: the paper marker is at 15 %
    path = save_figure(fig, results_dir / "slice_height.png")
    return [path]


if __name__ == "__main__":
    raise SystemExit(main())
