"""The paper's automatic labelling (section 4.1) measured against the simulator's ground truth.

Simulated rooms with people walking in front of a static robot carrying a 768-beam laser
(0.20-0.45 m high, the :mod:`lsn.studies.laser_sim` defaults) and a depth camera (Kinect v1 geometry at half resolution, 0.6 m high, 15 deg down).
Each cluster the labeller can see (at least half its points project into the image) is
labelled from the simulator's person masks (the best case of Mask R-CNN) and the camera
depth; its true label is whether most of its beams hit a person.

* Agreement (accuracy, precision, recall, Cohen's kappa) for several depth tolerances and
  without / with a 0.15 m sideways search, with the camera frame taken at the same instant
  as the scan and 0.2 s later (people walk on).
* Where it fails: legs out of the camera's view; legs in view labelled background (the camera
  sees them occluded, or the depth disagrees); background labelled leg (inside a person's
  mask and within the depth tolerance).
* What the labels are worth: a random forest trained on auto-labelled clusters against one
  trained on the true labels (same simulated training sequences, clusters the camera could
  not label left out), both tested on held-out simulated sequences (true labels) and on the
  real leg_tracker test bags.

Writes results/laser_autolabel/ (or --out): agreement.csv, failures.csv, training.csv,
config.json, agreement.png.

    python experiments/laser_autolabel.py            # the full study
    python experiments/laser_autolabel.py --quick    # 2 short sequences (the test)
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from pathlib import Path

import numpy as np

from lsn.config import to_dict
from lsn.eval.metrics import pr_curve
from lsn.laser.classifiers import ClassifierConfig, LegClassifier
from lsn.laser.features import FeatureConfig, compute_features
from lsn.laser.labelling import LabellingConfig, SimulatorMasks, agreement, label_clusters, project
from lsn.laser.segmentation import PAPER_SEGMENTATION, segment_scans
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_run_config
from lsn.studies.laser_sim import SimRecordingConfig, simulate, truth_labels

logger = logging.getLogger("laser_autolabel")

TOLERANCES = (0.05, 0.1, 0.25, 0.5, None)  # depth; None: no depth check
LATERAL = (0.0, 0.15)  # sideways search (m)


def _label(rec, seg, cfg: LabellingConfig) -> np.ndarray:
    return label_clusters(seg, SimulatorMasks(rec.masks, rec.depths if cfg.use_depth else None), rec.laser_to_camera,
                          rec.intrinsics, cfg)


def _failures(rec, seg, auto: np.ndarray, truth: np.ndarray) -> dict[str, int]:
    """Why labels disagree: legs out of view, masked-out legs, depth mismatches, background inside masks."""
    cam = rec.intrinsics
    w, h = cam.width, cam.height
    uv, _ = project(seg.points, rec.laser_to_camera, cam)
    u = np.round(uv[:, 0])
    v = np.round(uv[:, 1])
    inside = np.isfinite(u) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    ps = seg.scan[seg.cluster]
    mask_hit = np.zeros(len(u), dtype=bool)
    for s in np.unique(ps[inside]):
        idx = np.flatnonzero(inside & (ps == s))
        mask_hit[idx] = rec.masks[s][v[idx].astype(int), u[idx].astype(int)] >= 0
    frac_mask = np.add.reduceat(mask_hit.astype(float), seg.start) / np.maximum(
        np.add.reduceat(inside.astype(float), seg.start), 1.0)
    fn = (auto == 0) & (truth == 1)
    fp = (auto == 1) & (truth == 0)
    return {
        "legs_out_of_view": int(np.sum((auto < 0) & (truth == 1))),
        "fn_not_in_mask": int(np.sum(fn & (frac_mask < 0.5))),  # the camera saw something else there (occlusion)
        "fn_depth_mismatch": int(np.sum(fn & (frac_mask >= 0.5))),
        "fp_in_mask_within_tolerance": int(np.sum(fp)),
    }


def run(out: Path, quick: bool, seed: int, n_seq: int, n_frames: int) -> dict:
    t0 = time.perf_counter()
    seg_cfg = PAPER_SEGMENTATION  # the paper's 0.13 m jumps, 3 points
    feat = FeatureConfig(set="leg_tracker")
    base = SimRecordingConfig(n_sequences=n_seq, n_frames=n_frames, camera=True, seed=seed)
    sets = {0.0: simulate(base), 0.2: simulate(dataclasses.replace(base, camera_delay=0.2))}
    agree_rows, fail_rows = [], []
    for delay, recs in sets.items():
        segs = [segment_scans(r.scans, seg_cfg) for r in recs]
        truths = [truth_labels(s, r.person_id) for s, r in zip(segs, recs)]
        for lat in LATERAL:
            for tol in TOLERANCES:
                cfg = LabellingConfig(depth_tolerance=tol or 1.0, use_depth=tol is not None, lateral_tolerance=lat)
                autos = [_label(r, s, cfg) for r, s in zip(recs, segs)]
                a = agreement(np.concatenate(autos), np.concatenate(truths))
                key = {"camera_delay_s": delay, "lateral_tolerance_m": lat, "depth_tolerance_m": "none" if tol is None else tol}
                agree_rows.append({**key, **a})
                fails = [_failures(r, s, au, tr) for r, s, au, tr in zip(recs, segs, autos, truths)]
                fail_rows.append({**key, **{k: sum(f[k] for f in fails) for k in fails[0]}})
                logger.info("delay %.1f lateral %.2f tol %s: agreement %.3f precision %.3f recall %.3f kappa %.3f", delay,
                            lat, tol, a["agreement"], a["precision"], a["recall"], a["kappa"])
    # Training on auto labels vs true labels (delay 0.2 s, the paper's 0.25 m walking tolerance).
    recs = sets[0.2]
    n_train = max(1, (2 * len(recs)) // 3)
    lab_cfg = LabellingConfig(depth_tolerance=0.25, lateral_tolerance=0.15)
    Xa, ya, yt = [], [], []
    for r in recs[:n_train]:
        s = segment_scans(r.scans, seg_cfg)
        Xa.append(compute_features(s, feat))
        ya.append(_label(r, s, lab_cfg))
        yt.append(truth_labels(s, r.person_id))
    Xa, ya, yt = np.vstack(Xa), np.concatenate(ya), np.concatenate(yt)
    Xs, ys = [], []
    for r in recs[n_train:]:
        s = segment_scans(r.scans, seg_cfg)
        Xs.append(compute_features(s, feat))
        ys.append(truth_labels(s, r.person_id))
    Xs, ys = np.vstack(Xs), np.concatenate(ys)
    tests = {"sim held-out sequences": (Xs, ys)}
    if not quick:
        from lsn.data import data_path
        from lsn.laser.data import LEG_TRACKER_DIR, ClusterSet, load_negative_bag, load_positive_bag

        real = ClusterSet.concatenate(
            [load_positive_bag(data_path(*LEG_TRACKER_DIR, f"positive_{i}_extracted.bag"), seg_cfg, feat) for i in (6, 7)]
            + [load_negative_bag(data_path(*LEG_TRACKER_DIR, "negative_2.bag"), seg_cfg, feat, ("/rear_scan",))])
        tests["real test bags"] = (real.X, real.y)
    ccfg = ClassifierConfig(n_estimators=10 if quick else 100, min_samples_leaf=5, class_weight="balanced")
    labelled = ya >= 0
    train_rows = []
    for name, X, y in (("auto labels", Xa[labelled], ya[labelled]), ("true labels (same clusters)", Xa[labelled], yt[labelled]),
                       ("true labels (all clusters)", Xa, yt)):
        clf = LegClassifier(ccfg, random_state=seed).fit(X, y)
        for tname, (Xt, ytt) in tests.items():
            train_rows.append({"trained_on": name, "train_clusters": len(y), "train_legs": int(y.sum()), "tested_on": tname,
                               "max_f1": pr_curve(ytt, clf.decision_scores(Xt))["max_f1"]})
            logger.info("%s -> %s: max F1 %.3f", name, tname, train_rows[-1]["max_f1"])
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "agreement.csv", agree_rows)
    write_csv(out / "failures.csv", fail_rows)
    write_csv(out / "training.csv", train_rows)
    write_run_config(out, {"quick": quick, "seed": seed, "simulation": to_dict(base), "camera_delays_s": list(sets),
                           "depth_tolerances_m": [t if t is not None else "none" for t in TOLERANCES],
                           "labelling": to_dict(lab_cfg), "segmentation": to_dict(seg_cfg), "features": to_dict(feat),
                           "classifier": to_dict(ccfg), "seconds": time.perf_counter() - t0})
    plot(out)
    return {"agreement": agree_rows, "training": train_rows}


def _num(text: str) -> float:
    """A CSV cell as a number; an empty cell (undefined, e.g. precision without positives) is NaN."""
    return float(text) if text != "" else float("nan")


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()

    rows = read_csv(Path(results_dir) / "agreement.csv")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for key in dict.fromkeys((r["camera_delay_s"], r["lateral_tolerance_m"]) for r in rows):
        sel = [r for r in rows if (r["camera_delay_s"], r["lateral_tolerance_m"]) == key]
        x = np.arange(len(sel))
        tag = f"camera +{key[0]} s, sideways {key[1]} m"
        axes[0].plot(x, [_num(r["precision"]) for r in sel], "o-", label=f"precision, {tag}")
        axes[0].plot(x, [_num(r["recall"]) for r in sel], "s--", label=f"recall, {tag}")
        axes[1].plot(x, [_num(r["kappa"]) for r in sel], "o-", label=tag)
        for ax in axes:
            ax.set_xticks(x, [r["depth_tolerance_m"] for r in sel])
    axes[0].set_ylabel("auto label vs truth")
    axes[1].set_ylabel("Cohen's kappa")
    for ax in axes:
        ax.set_xlabel("depth tolerance (m)")
        ax.legend(fontsize=7)
        ax.set_ylim(0, 1.02)
    path = save_figure(fig, Path(results_dir) / "agreement.png")
    return [path]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="tiny run for the test suite")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_autolabel)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sequences", type=int, default=None, help="simulated sequences (default 12; quick 2)")
    p.add_argument("--frames", type=int, default=None, help="scans per sequence (default 25; quick 3)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    out = args.out or results_root() / "laser_autolabel"
    run(out, args.quick, args.seed, args.sequences or (2 if args.quick else 12), args.frames or (3 if args.quick else 25))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
