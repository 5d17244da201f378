"""People from legs on the person-following benchmark bag: precision, recall, F1 at 0.5 m and 0.75 m.

``person_following_outdoor_1.bag.zip`` (leg_tracker_benchmarks): 7,170 scans of a 245-beam
scanner; the followed person's centre is clicked in 6,179 of them (id 2), no one in 991.
Only that person is annotated, so false positives are counted only in scans that carry an
annotation ("annotated"; another real passer-by there still counts against us), and for
reference in every scan ("all"). Matching: Hungarian within the radius (lsn.eval). Also
"top-1": only the best-scoring person of each scan, as a follower would use it.

The detector is the shipped model (trained on the leg_tracker bags only: the benchmark is
unseen), with its legs paired into people in three ways (a lone leg is a person always,
only when occluded, never). The precision-recall curve sweeps the person-score threshold.

Writes results/laser_people/ (or --out): people.csv, pr_people.csv, config.json, people.png.

    python experiments/laser_people.py            # the whole bag
    python experiments/laser_people.py --quick    # its first 300 scans (the test)
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from pathlib import Path

import numpy as np

from lsn.config import to_dict
from lsn.laser.detector import DEFAULT_MODEL, LaserLegDetector
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_run_config
from lsn.studies.laser_evaluation import people_counts

logger = logging.getLogger("laser_people")

BAG = ("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")


def _top1(dets: list) -> list:
    out = []
    for d in dets:
        k = min(1, len(d.people))
        people = dataclasses.replace(d.people, positions=d.people.positions[:k], scores=d.people.scores[:k],
                                     legs=d.people.legs[:k])
        out.append(dataclasses.replace(d, people=people))
    return out


def run(out: Path, quick: bool, model: Path) -> dict:
    from lsn.data import data_path
    from lsn.io.bag import read_scans_with_tracks

    t0 = time.perf_counter()
    pairs = read_scans_with_tracks(data_path(*BAG), "/scan_base2", "/ground_truth_people_tracks")
    if quick:
        pairs = pairs[:300]
    scans = [p[0] for p in pairs]
    truths = [p[1] for p in pairs]
    base = LaserLegDetector.load(model)
    rows, pr = [], []
    for single in ("always", "occluded", "never"):
        cfg = dataclasses.replace(base.config, pairing=dataclasses.replace(base.config.pairing, single_leg=single))
        det = LaserLegDetector.load(model, cfg)
        t1 = time.perf_counter()
        dets = det.detect_batch(scans)
        dt = time.perf_counter() - t1
        for mode, ds in (("all people", dets), ("top-1", _top1(dets))):
            for radius in (0.5, 0.75):
                for count_fp in ("annotated", "all"):
                    c = people_counts(ds, truths, radius, count_fp=count_fp)
                    rows.append({"single_leg": single, "people": mode, "radius_m": radius, "fp_counted_in": count_fp,
                                 "precision": c.precision, "recall": c.recall, "f1": c.f1, "tp": c.tp, "fp": c.fp,
                                 "fn": c.fn, "scans": c.frames, "fp_per_scan": c.fp_per_frame, "scans_per_s": len(scans) / dt})
            if mode == "all people":
                scores = np.unique(np.concatenate([d.people.scores for d in dets] + [np.zeros(1)]))
                for thr in np.quantile(scores, np.linspace(0, 1, 40)):
                    c = people_counts(ds, truths, 0.75, min_score=float(thr), count_fp="annotated")
                    pr.append({"single_leg": single, "threshold": float(thr), "precision": c.precision, "recall": c.recall,
                               "f1": c.f1})
        logger.info("single_leg=%s: %s", single, [(r["people"], r["radius_m"], r["fp_counted_in"], round(r["f1"], 3))
                                                  for r in rows if r["single_leg"] == single])
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "people.csv", rows)
    write_csv(out / "pr_people.csv", pr)
    n_annot = sum(1 for t in truths if t)
    write_run_config(out, {"quick": quick, "model": model.name, "model_training": base.training_info_.get("positive_bags"),
                           "detector": to_dict(base.config), "scans": len(scans), "annotated_scans": n_annot,
                           "seconds": time.perf_counter() - t0})
    plot(out)
    return {"rows": rows}


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()

    rows = read_csv(Path(results_dir) / "pr_people.csv")
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for single in dict.fromkeys(r["single_leg"] for r in rows):
        sel = [r for r in rows if r["single_leg"] == single and r["precision"] not in ("", "nan")]
        ax.plot([float(r["recall"]) for r in sel], [float(r["precision"]) for r in sel], ".-", label=f"lone leg: {single}")
    ax.set_xlabel("recall (followed person, 0.75 m)")
    ax.set_ylabel("precision (FP in annotated scans)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("people on person_following_outdoor_1")
    path = save_figure(fig, Path(results_dir) / "people.png")
    return [path]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="the first 300 scans (the test)")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_people)")
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="laser model file (default: the shipped one)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    run(args.out or results_root() / "laser_people", args.quick, args.model)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
