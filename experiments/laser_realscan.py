"""Every figure of the laser detector across scanners (issue 13): real benchmark, negative bag, simulated presets,
sim-to-real transfer, speed.

Parts (``--parts``, all by default):

* ``benchmark`` -- people precision, recall, F1 at 0.5 m (and 0.75 m) on ``person_following_outdoor_1``
  (leg_tracker_benchmarks), within its annotated span (first to last annotated scan). The bag is never
  used in training or threshold choice. False positives are counted in every scan of the span ("all")
  and only in annotated scans ("annotated"; only the followed person is annotated).
* ``negative`` -- false people a scan on the topics of ``negative_2.bag`` the model was *not* trained on
  (its metadata's ``negative_topics``); a topic it was trained on is reported as not held out.
* ``sim`` -- for every scanner preset of :data:`lsn.studies.laser_sim.PEOPLE_SCANNERS`, new simulated rooms
  (seeds never used in training): recall of walking people within 3 m (0.5 m match; people hit by >= 3
  beams and moving >= 0.3 m/s at that scan: the rooms' walkers stop at their paths' ends, and those
  standing are a detection of a still person, a single-scan detector's hardest case), the same for
  everyone within 3 m (standing people too), false people a scan beside them, and false people a scan in
  furnished empty rooms (chairs, tables, stools, poles, posts, corners).
* ``misses`` -- the simulated people of ``sim`` found and missed, described (``misses.csv``): the clusters
  holding them (none, one, two or more; one 0.2 m or wider), their best leg score, the best person score
  within 0.5 m (and whether one reached the threshold but lost to a better one), the share standing still.
* ``transfer`` -- leg F1 (threshold 0.5) on the real positive bags of a leg classifier trained on simulation
  only (all presets) against one trained on real bags (3 folds by bag, each bag scored by a classifier
  that did not see it); and the real-vs-simulated AUC of a random forest on the cluster features, for
  the leg_tracker preset without domain randomisation (fixed noise, height, no clutter) and with it.
* ``steps`` -- the real recordings resampled to coarser angular steps (every k-th beam, k = 1-4: the bags'
  0.35 deg to 0.70, 1.05 and 1.41 deg, :func:`lsn.laser.data.decimate_scans`): the benchmark's people
  precision, recall, F1 at 0.5 m and false people a scan on every topic of the negative bag (``steps.csv``).
  Training reads the real bags at k = 1-3 (``LaserTrainingConfig.decimate``), so k = 4 is a step no real scan
  of training had, and the benchmark bag is never in training at any step.
* ``background`` -- what the still scanner's static background (``lsn detect laser``'s default:
  :meth:`LaserLegDetector.static_background`, primed with the recording's first 10 s) changes, with its
  lower threshold while the scanner stands still and without (``background.csv``): the benchmark bag (a moving robot; people
  counted as in ``benchmark``), the positive bags (a still scanner; their labelled legs paired into people,
  :func:`lsn.laser.data.people_of_legs`; the shipped model was trained on them), every topic of the negative
  bag (a robot driving) and, for every scanner preset, new simulated furnished rooms seen by a still scanner
  at 10 Hz for 30 s, with 3 walkers (recall within 3 m as ``sim``; false people beside them) and empty.
* ``speed`` -- scans per second of ``detect_batch`` (batches of 256) on the shared positive bags' scans.

Writes results/laser_real/ (or --out): figures.json (every figure with its target), benchmark.csv,
sim.csv, threshold.csv (person-score sweep on the simulated rooms, for choosing ``min_score``), misses.csv, steps.csv,
background.csv, config.json, figures.png.

    python experiments/laser_realscan.py                    # the shipped model
    python experiments/laser_realscan.py --quick            # fewer scans and rooms (the test)
    python experiments/laser_realscan.py --model m.npz --parts benchmark negative
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from lsn.config import to_dict
from lsn.laser.classifiers import LegClassifier
from lsn.laser.data import LEG_TRACKER_DIR, NEGATIVE_BAGS, NEGATIVE_TOPICS, POSITIVE_BAGS, ClusterSet
from lsn.laser.detector import DEFAULT_MODEL, SCAN_BACKGROUND, LaserLegDetector
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_json, write_run_config
from lsn.studies.laser_evaluation import (
    benchmark_people,
    binary_scores,
    domain_auc,
    false_people_per_scan,
    sim_people_counts,
)
from lsn.studies.laser_sim import PEOPLE_SCANNERS, SimRecordingConfig, cluster_sets, simulate
from lsn.studies.laser_training import LaserTrainingConfig, real_training_data, recording_of, sim_training_data

logger = logging.getLogger("laser_realscan")

BAG = ("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
PARTS = ("benchmark", "negative", "sim", "misses", "transfer", "steps", "background", "speed")
STEP_FACTORS = (1, 2, 3, 4)
"""Every k-th beam of the real scans for the ``steps`` part (training reads the real bags at 1-3)."""
WALKING_SPEED = 0.3
"""m/s: a simulated person moving at least this fast at a scan is walking (the walkers stop at their paths' ends)."""
EVAL_SEED = 90_000
"""Seed of the evaluation rooms (training draws its rooms from seeds below 1,000 x (seed + 1))."""

TARGETS = {
    "benchmark_f1_0.5m": ">= 0.8",
    "negative_false_people_per_scan": "<= 0.2",
    "sim_empty_false_people_per_scan": "<= 0.2 for every preset",
    "sim_recall_3m": "(everyone within 3 m, standing people too; for reference)",
    "sim_recall_3m_walking": ">= 0.85 for every preset",
    "sim_only_leg_f1_ratio": ">= 0.9",
    "real_vs_sim_auc": "toward 0.5",
    "scans_per_s": ">= 2000",
}


def _benchmark_scans(quick: bool) -> tuple[list, list]:
    """The benchmark bag's scans and their annotated people (``--quick``: the first 1,500)."""
    from lsn.data import data_path
    from lsn.io.bag import read_scans_with_tracks

    pairs = read_scans_with_tracks(data_path(*BAG), "/scan_base2", "/ground_truth_people_tracks")
    if quick:
        pairs = pairs[:1500]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def _negative_scans(bag: str, topic: str, quick: bool) -> list:
    """One topic of a negative bag (``--quick``: the first 150 scans)."""
    from lsn.data import data_path
    from lsn.io.bag import read_scans

    return read_scans(data_path(*LEG_TRACKER_DIR, bag), topic)[: 150 if quick else None]


def _trained_topics(det: LaserLegDetector, bag: str) -> list[str]:
    """The topics of negative ``bag`` the model was trained on (its metadata; without it: all of them)."""
    trained_on = det.training_info_.get("negative_topics", {})
    return trained_on.get(bag, list(NEGATIVE_TOPICS)) if isinstance(trained_on, dict) else list(NEGATIVE_TOPICS)


def _benchmark(det: LaserLegDetector, thr0: float, quick: bool) -> tuple[dict, list[dict], list[dict]]:
    scans, truths = _benchmark_scans(quick)
    dets = det.detect_batch(scans)
    rows = [r | {"min_score": thr0} for radius in (0.5, 0.75) for r in benchmark_people(dets, truths, radius, thr0)]
    sweep = []
    for thr in np.round(np.arange(0.2, 1.0, 0.05), 2):
        for r in benchmark_people(dets, truths, 0.5, min_score=float(thr)):
            sweep.append(r | {"min_score": float(thr)})
    main = next(r for r in rows if r["radius_m"] == 0.5 and r["fp_counted_in"] == "all")
    annot = next(r for r in rows if r["radius_m"] == 0.5 and r["fp_counted_in"] == "annotated")
    logger.info("benchmark: %s", {k: round(v, 3) for k, v in main.items() if isinstance(v, float)})
    # for reference: the people of the tracks, as `lsn track laser` gives them (a bag without odometry), counted
    # the same way
    tracked = benchmark_people(_tracked_people(det, scans), truths, 0.5)
    t_main = next(r for r in tracked if r["fp_counted_in"] == "all")
    logger.info("benchmark, tracks: %s", {k: round(v, 3) for k, v in t_main.items() if isinstance(v, float)})
    return {"benchmark_f1_0.5m": main["f1"], "benchmark_precision_0.5m": main["precision"],
            "benchmark_recall_0.5m": main["recall"], "benchmark_scans": main["scans"],
            "benchmark_f1_0.5m_fp_in_annotated_scans": annot["f1"],
            "benchmark_precision_0.5m_fp_in_annotated_scans": annot["precision"],
            "benchmark_tracks_f1_0.5m": t_main["f1"], "benchmark_tracks_precision_0.5m": t_main["precision"],
            "benchmark_tracks_recall_0.5m": t_main["recall"]}, rows, sweep


def _tracked_people(det: LaserLegDetector, scans: list) -> list:
    """Per scan, the confirmed tracks of ``lsn track laser`` (no odometry) as a detection's ``people``."""
    from types import SimpleNamespace

    from lsn.laser.people import People
    from lsn.tracking.recording import laser_tracking_config, laser_tracking_detector, track_laser_scans

    frames = track_laser_scans(scans, laser_tracking_detector(det), config=laser_tracking_config(True))
    return [SimpleNamespace(people=People(np.array([t.position for t in f.tracks]).reshape(-1, 2),
                                          np.array([t.score for t in f.tracks], dtype=np.float64),
                                          np.full((len(f.tracks), 2), -1, dtype=np.int64))) for f in frames]


def _negative(det: LaserLegDetector, thr0: float, quick: bool) -> dict:
    out: dict[str, Any] = {}
    for bag in NEGATIVE_BAGS:
        used = _trained_topics(det, bag)
        for topic in NEGATIVE_TOPICS:
            scans = _negative_scans(bag, topic, quick)
            fp = false_people_per_scan(det.detect_batch(scans), thr0)
            key = f"{bag}:{topic}"
            out[key] = {"false_people_per_scan": fp, "scans": len(scans), "held_out": topic not in used}
            logger.info("negative %s: %.3f false people a scan (held out: %s)", key, fp, topic not in used)
    held = [v for v in out.values() if v["held_out"]]
    total = sum(v["false_people_per_scan"] * v["scans"] for v in held)
    return {"negative_false_people_per_scan": total / sum(v["scans"] for v in held) if held else float("nan"),
            "negative_topics": out}


def _sim(det: LaserLegDetector, thr0: float, quick: bool) -> tuple[dict, list[dict], list[dict]]:
    n_seq, n_frames = (2, 10) if quick else (4, 25)
    rows, sweep_rows = [], []
    thresholds = np.round(np.arange(0.2, 0.96, 0.05), 2)
    for i, scanner in enumerate(PEOPLE_SCANNERS):
        row: dict[str, Any] = {"scanner": scanner}
        for n_people, tag in ((3, "people"), (0, "empty")):
            cfg = SimRecordingConfig(n_sequences=n_seq, n_frames=n_frames, n_people=n_people, scanner=scanner,
                                     clutter_per_m2=0.15, randomise_scanner=True,
                                     seed=EVAL_SEED + 10 * i + (1 if n_people == 0 else 0))
            recs = simulate(cfg)
            dets = det.detect_batch([s for r in recs for s in r.scans])
            if n_people:
                c = sim_people_counts(dets, recs, radius=0.5, max_range=3.0, min_score=thr0)
                row |= {"recall_3m": c["recall"], "people_3m": c["people"], "false_people_per_scan": c["fp"] / c["scans"]}
                # the figure: walking people (the rooms' walkers stop at their paths' ends and stand)
                w = sim_people_counts(dets, recs, radius=0.5, max_range=3.0, min_score=thr0, min_speed=WALKING_SPEED)
                row |= {"recall_3m_walking": w["recall"], "people_3m_walking": w["people"]}
                for thr in thresholds:
                    ct = sim_people_counts(dets, recs, radius=0.5, max_range=3.0, min_score=float(thr))
                    sweep_rows.append({"scanner": scanner, "rooms": "people", "min_score": float(thr),
                                       "recall_3m": ct["recall"], "false_people_per_scan": ct["false_people_per_scan"]})
            else:
                row["empty_false_people_per_scan"] = false_people_per_scan(dets, thr0)
                for thr in thresholds:
                    sweep_rows.append({"scanner": scanner, "rooms": "empty", "min_score": float(thr), "recall_3m": "",
                                       "false_people_per_scan": false_people_per_scan(dets, float(thr))})
            row[f"{tag}_scans"] = len(dets)
        logger.info("sim %s: %s", scanner, {k: (round(v, 3) if isinstance(v, float) else v) for k, v in row.items()})
        rows.append(row)
    return {"sim_recall_3m": {r["scanner"]: r["recall_3m"] for r in rows},
            "sim_recall_3m_walking": {r["scanner"]: r["recall_3m_walking"] for r in rows},
            "sim_recall_3m_walking_min": min(r["recall_3m_walking"] for r in rows),
            "sim_people_false_people_per_scan": {r["scanner"]: r["false_people_per_scan"] for r in rows},
            "sim_empty_false_people_per_scan": {r["scanner"]: r["empty_false_people_per_scan"] for r in rows},
            "sim_recall_3m_min": min(r["recall_3m"] for r in rows),
            "sim_empty_false_people_per_scan_max": max(r["empty_false_people_per_scan"] for r in rows)}, rows, sweep_rows


def _misses(det: LaserLegDetector, thr0: float, quick: bool) -> tuple[dict, list[dict]]:
    """What the simulated people within 3 m that ``_sim`` counts look like, found and missed: how many clusters
    hold their beams (>= half of a cluster's beams on the person), the widest one (>= 0.2 m: both legs merged
    or a dress), their best leg score, the best person-hypothesis score within 0.5 m, and whether they stand
    (the walkers stop at their paths' ends: same place as in the scan before). Found: matched by a reported person
    (as ``_sim`` counts); a missed person may still have a hypothesis reaching ``min_score`` that lost to a
    better one nearby (non-maximum suppression) or to another person in the matching."""
    from lsn.eval.matching import match_positions
    from lsn.laser.features import compute_features
    from lsn.laser.people import person_candidates
    from lsn.laser.segmentation import segment_scans

    cfg = det.config
    n_seq, n_frames = (2, 10) if quick else (4, 25)
    rows = []
    for i, scanner in enumerate(PEOPLE_SCANNERS):
        sim = SimRecordingConfig(n_sequences=n_seq, n_frames=n_frames, n_people=3, scanner=scanner,
                                 clutter_per_m2=0.15, randomise_scanner=True, seed=EVAL_SEED + 10 * i)
        people = []
        for rec in simulate(sim):
            seg = segment_scans(rec.scans, cfg.segmentation)
            scores = det.classifier_.decision_scores(compute_features(seg, cfg.features)) if seg.n_clusters else np.zeros(0)
            cent, widths = seg.centroids(), seg.widths()
            hyp = person_candidates(cent, scores, widths, seg.occluded(), seg.scan, len(rec.scans), cfg.pairing)
            p_scores = det.person_classifier_.decision_scores(hyp.features) if len(hyp) else np.zeros(0)
            dets = det.detect_batch(rec.scans)
            # the person each cluster belongs to (most of its beams), -1 none
            pid = rec.person_id[seg.scan[seg.cluster], seg.beam]
            owner = np.full(seg.n_clusters, -1)
            for k in range(seg.n_clusters):
                ids, counts = np.unique(pid[seg.start[k]:seg.start[k] + seg.count[k]], return_counts=True)
                if ids[np.argmax(counts)] >= 0 and counts.max() * 2 >= seg.count[k]:
                    owner[k] = ids[np.argmax(counts)]
            for f, truth in enumerate(rec.people):
                before = {int(q[0]): q[1:] for q in rec.people[f - 1]} if f else {}
                m = match_positions(dets[f].people.positions[dets[f].people.scores >= thr0], truth[:, 1:3], 0.5)
                matched = set(m.pairs[:, 1].tolist())
                for t, (j, x, y) in enumerate(truth):
                    j = int(j)
                    if np.count_nonzero(rec.person_id[f] == j) < 3 or np.hypot(x, y) > 3.0:
                        continue
                    mine = np.flatnonzero((seg.scan == f) & (owner == j))
                    near = (hyp.scan == f) & (np.hypot(hyp.positions[:, 0] - x, hyp.positions[:, 1] - y) <= 0.5)
                    best = float(p_scores[near].max()) if near.any() else 0.0
                    people.append({"found": t in matched, "hypothesis": best >= thr0, "clusters": mine.size,
                                   "wide": bool(mine.size and widths[mine].max() >= 0.2),
                                   "leg_score": float(scores[mine].max()) if mine.size else 0.0, "person_score": best,
                                   "standing": j in before and float(np.hypot(*(before[j] - (x, y)))) < 0.02})
        for found in (True, False):
            sel = [q for q in people if q["found"] == found]
            n = max(len(sel), 1)
            rows.append({"scanner": scanner, "people": "found" if found else "missed", "n": len(sel),
                         "share_0_clusters": sum(q["clusters"] == 0 for q in sel) / n,
                         "share_1_cluster": sum(q["clusters"] == 1 for q in sel) / n,
                         "share_2plus_clusters": sum(q["clusters"] >= 2 for q in sel) / n,
                         "share_wide_cluster": sum(q["wide"] for q in sel) / n,
                         "share_standing": sum(q["standing"] for q in sel) / n,
                         "share_hypothesis_at_min_score": sum(q["hypothesis"] for q in sel) / n,
                         "median_best_leg_score": float(np.median([q["leg_score"] for q in sel])) if sel else float("nan"),
                         "median_best_person_score": float(np.median([q["person_score"] for q in sel])) if sel else float("nan")})
        logger.info("misses %s: %s", scanner, {k: (round(v, 2) if isinstance(v, float) else v) for k, v in rows[-1].items()})
    missed = [r for r in rows if r["people"] == "missed"]
    return {"sim_missed_one_cluster_share": {r["scanner"]: r["share_1_cluster"] for r in missed},
            "sim_missed_standing_share": {r["scanner"]: r["share_standing"] for r in missed},
            "sim_missed_median_best_leg_score": {r["scanner"]: r["median_best_leg_score"] for r in missed}}, rows


def _transfer(det: LaserLegDetector, quick: bool) -> dict:
    cfg = det.config
    training = LaserTrainingConfig(decimate=(1,))
    real = real_training_data(cfg, training)
    pos_names = set(POSITIVE_BAGS)
    is_pos = np.array([s in pos_names for s in real.sources])[real.group]
    pos = real.subset(is_pos)
    # real-trained: each positive bag scored by a classifier trained on the other bags (3 folds by bag) + negatives
    bags = sorted(pos_names)
    fold_of = {b: k % 3 for k, b in enumerate(bags)}
    real_scores = np.zeros(len(pos))
    pos_fold = np.array([fold_of.get(s, -1) for s in pos.sources])[pos.group]
    neg = real.subset(~is_pos)
    for f in range(3):
        train_pos = pos.subset(pos_fold != f)
        tr = ClusterSet.concatenate([train_pos, neg])
        clf = LegClassifier(cfg.classifier, random_state=0).fit(tr.X, tr.y)
        real_scores[pos_fold == f] = clf.decision_scores(pos.X[pos_fold == f])
    real_f1 = binary_scores(pos.y, real_scores, cfg.classifier.threshold)
    # simulation only: every preset (the training run's cached rooms)
    # (--quick: a few small rooms a preset instead of the training run's cached ones)
    sim_training = LaserTrainingConfig(sim_sequences=2, sim_empty_sequences=1, sim_frames=10) if quick else LaserTrainingConfig()
    sim = sim_training_data(cfg, sim_training)
    clf = LegClassifier(cfg.classifier, random_state=0).fit(sim.X, sim.y)
    sim_f1 = binary_scores(pos.y, clf.decision_scores(pos.X), cfg.classifier.threshold)
    logger.info("leg F1 on the real bags: real-trained %.3f, simulation-only %.3f", real_f1["f1"], sim_f1["f1"])
    # real vs simulated, leg_tracker scanner: before (no randomisation, no clutter) and after
    n_seq = 3 if quick else 6
    plain = SimRecordingConfig(n_sequences=n_seq, n_frames=30, n_people=3, scanner="leg_tracker",
                               mount_height_range=(0.0, 0.0), clutter_per_m2=0.0, randomise_scanner=False,
                               seed=EVAL_SEED + 500)
    before = cluster_sets(simulate(plain), cfg.segmentation, cfg.features)
    lt = np.array([s.startswith("leg_tracker:") for s in sim.sources])[sim.group]
    after = sim.subset(lt)
    recs = sorted({recording_of(s) for s in real.sources})
    real_rec = np.array([recs.index(recording_of(s)) for s in real.sources])[real.group]
    auc: dict[str, float] = {}
    for name, s in (("before", before), ("after", after)):
        s_rec = s.group + len(recs)
        auc[f"all_{name}"] = domain_auc(real.X, s.X, real_rec, s_rec)
        auc[f"legs_{name}"] = domain_auc(real.X[real.y == 1], s.X[s.y == 1], real_rec[real.y == 1], s_rec[s.y == 1])
    logger.info("real-vs-simulated AUC: %s", {k: round(v, 3) for k, v in auc.items()})
    return {"real_trained_leg_f1": real_f1["f1"], "sim_only_leg_f1": sim_f1["f1"],
            "sim_only_leg_f1_ratio": sim_f1["f1"] / real_f1["f1"] if real_f1["f1"] else float("nan"),
            "real_trained_leg": real_f1, "sim_only_leg": sim_f1,
            "real_vs_sim_auc": auc, "transfer_note": "leg classifiers of the model's config without hard-negative "
            "weights; real-trained: 3 folds by positive bag, the negative bag's topics all in training"}


def _steps(det: LaserLegDetector, thr0: float, quick: bool) -> tuple[dict, list[dict]]:
    from lsn.laser.data import decimate_scans

    scans, truths = _benchmark_scans(quick)
    decimations = (det.training_info_.get("training") or {}).get("decimate")
    negative = {f"{bag.split('.')[0]}{topic.replace('/', ':')}": (_negative_scans(bag, topic, quick),
                                                                 topic in _trained_topics(det, bag))
                for bag in NEGATIVE_BAGS for topic in NEGATIVE_TOPICS}
    rows: list[dict] = []
    for k in STEP_FACTORS:
        step = float(np.degrees(scans[0].angle_increment)) * k
        bench = benchmark_people(det.detect_batch(decimate_scans(scans, k)), truths, 0.5, thr0)
        main = next(r for r in bench if r["fp_counted_in"] == "all")
        row: dict[str, Any] = {"factor": k, "benchmark_step_deg": step, "benchmark_beams": len(scans[0].ranges[::k]),
                               "benchmark_precision": main["precision"], "benchmark_recall": main["recall"],
                               "benchmark_f1": main["f1"]}
        for name, (neg, trained) in negative.items():
            row[f"{name}_false_people_per_scan"] = false_people_per_scan(det.detect_batch(decimate_scans(neg, k)), thr0)
            row[f"{name}_in_training"] = trained and (decimations is None or k in decimations)
        logger.info("steps x%d (%.2f deg): %s", k, step, {a: round(v, 3) for a, v in row.items() if isinstance(v, float)})
        rows.append(row)
    return {"steps": {str(r["factor"]): r for r in rows}}, rows


BACKGROUND_RUNS = {"off": None, "static only": dataclasses.replace(SCAN_BACKGROUND, still_min_score=None),
                   "on (default)": SCAN_BACKGROUND}
"""The ``background`` part's runs: single scans; the static background keeping the detector's threshold; the
default background, whose still scanner reports people from score 0.3."""


def _background(det: LaserLegDetector, quick: bool) -> tuple[dict, list[dict]]:
    """``det``: the detector as shipped (threshold 0.5)."""
    from lsn.data import data_path
    from lsn.io.bag import read_labelled_scans
    from lsn.laser.data import people_of_legs

    rows: list[dict] = []

    def runs(scans: list) -> dict[str, list]:
        out = {}
        for name, cfg in BACKGROUND_RUNS.items():
            bg = None if cfg is None else det.prime_background(det.static_background(cfg), scans)
            out[name] = det.detect_batch(scans, background=bg)
        return out

    def add(recording: str, sensor: str, dets: list[dict[str, list]], truths: list | None) -> None:
        for name in BACKGROUND_RUNS:
            row = {"recording": recording, "scanner": sensor, "background": name, "scans": sum(len(d[name]) for d in dets)}
            if truths is None:
                row["false_people_per_scan"] = false_people_per_scan([x for d in dets for x in d[name]])
            else:
                c = [benchmark_people(d[name], t, 0.5)[0] for d, t in zip(dets, truths)]  # FP in every scan of the span
                tp, fp, fn, span = (sum(r[x] for r in c) for x in ("tp", "fp", "fn", "scans"))
                row |= {"scans": span, "precision": tp / max(tp + fp, 1), "recall": tp / max(tp + fn, 1),
                        "f1": 2 * tp / max(2 * tp + fp + fn, 1), "false_people_per_scan": fp / max(span, 1)}
            rows.append(row)

    scans, truths = _benchmark_scans(quick)
    add("benchmark person_following_outdoor_1 (robot moving)", "real", [runs(scans)], [truths])
    pos, pos_truths = [], []
    for bag in POSITIVE_BAGS[:2] if quick else POSITIVE_BAGS:
        labelled = read_labelled_scans(data_path(*LEG_TRACKER_DIR, bag), "/training_scan", "/leg_cluster_positions")
        pos.append(runs([s for s, _ in labelled]))
        pos_truths.append([[(0, xy) for xy in people_of_legs(legs)] for _, legs in labelled])
    add("positive bags (still scanner; trained on)", "real", pos, pos_truths)
    for bag in NEGATIVE_BAGS:
        for topic in NEGATIVE_TOPICS:
            add(f"{bag}:{topic} (robot driving)", "real", [runs(_negative_scans(bag, topic, quick))], None)
    n_seq, n_frames = (1, 120) if quick else (4, 300)
    for i, scanner in enumerate(PEOPLE_SCANNERS):
        for n_people in (3, 0):
            cfg = SimRecordingConfig(n_sequences=n_seq, n_frames=n_frames, frame_rate=10.0, n_people=n_people,
                                     scanner=scanner, clutter_per_m2=0.15, randomise_scanner=True,
                                     seed=EVAL_SEED + 500 + 10 * i + (1 if n_people == 0 else 0))
            recs = simulate(cfg)
            dets = [runs(r.scans) for r in recs]
            if not n_people:
                add("simulated furnished rooms with nobody (still scanner at 10 Hz for 30 s)", scanner, dets, None)
                continue
            for name in BACKGROUND_RUNS:
                flat = [x for d in dets for x in d[name]]
                c = sim_people_counts(flat, recs, radius=0.5, max_range=3.0)
                w = sim_people_counts(flat, recs, radius=0.5, max_range=3.0, min_speed=WALKING_SPEED)
                rows.append({"recording": "simulated furnished rooms with 3 walkers (still scanner at 10 Hz for 30 s)",
                             "scanner": scanner, "background": name, "scans": len(flat), "recall": c["recall"],
                             "recall_walking": w["recall"], "false_people_per_scan": c["false_people_per_scan"]})
    columns = ("recording", "scanner", "background", "scans", "precision", "recall", "recall_walking", "f1",
               "false_people_per_scan")
    rows = [{k: r.get(k, "") for k in columns} for r in rows]
    for r in rows:
        logger.info("background: %s", {k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items() if v != ""})

    def pick(rec: str, key: str) -> dict:
        return {f"{r['scanner']}:{r['background']}": r[key] for r in rows if r["recording"].startswith(rec)}

    return {"background_benchmark_f1_0.5m": pick("benchmark", "f1"),
            "background_positive_f1_0.5m": pick("positive", "f1"),
            "background_sim_empty_false_people_per_scan": pick("simulated furnished rooms with nobody",
                                                                "false_people_per_scan"),
            "background_sim_recall_3m_walking": pick("simulated furnished rooms with 3", "recall_walking"),
            "background_sim_false_people_beside_walkers": pick("simulated furnished rooms with 3",
                                                                "false_people_per_scan")}, rows


def _speed(det: LaserLegDetector) -> dict:
    from lsn.data import data_path
    from lsn.io.bag import read_scans

    scans = [s for b in POSITIVE_BAGS for s in read_scans(data_path(*LEG_TRACKER_DIR, b), "/training_scan")]
    best = cpu = float("inf")
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        for a in range(0, len(scans), 256):
            det.detect_batch(scans[a:a + 256])
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    logger.info("speed: %.0f scans/s (wall), %.0f scans/s of CPU time", len(scans) / best, len(scans) / cpu)
    return {"scans_per_s": len(scans) / best, "scans_per_cpu_s": len(scans) / cpu, "speed_scans": len(scans),
            "load_average_1min": os.getloadavg()[0], "cpu_count": os.cpu_count()}


def run(out: Path, quick: bool, model: Path, parts: tuple[str, ...]) -> dict:
    t0 = time.perf_counter()
    det = LaserLegDetector.load(model)
    thr0 = det.config.pairing.min_score
    # every person kept (min_score 0), so that one run serves every threshold: a person that suppresses
    # another outscores it, so thresholding afterwards equals thresholding inside the detector
    cfg = det.config
    det0 = LaserLegDetector.load(model, dataclasses.replace(cfg, pairing=dataclasses.replace(cfg.pairing, min_score=0.0)))
    # a run of some parts updates their figures in an existing figures.json of the same model
    old = out / "figures.json"
    figures: dict[str, Any] = {}
    if set(parts) != set(PARTS) and old.is_file():
        figures = json.loads(old.read_text())
        if figures.get("model") != model.name:
            figures = {}
    figures |= {"model": model.name, "min_score": thr0}
    out.mkdir(parents=True, exist_ok=True)
    if "benchmark" in parts:
        f, rows, sweep = _benchmark(det0, thr0, quick)
        figures |= f
        write_csv(out / "benchmark.csv", rows + sweep)
    if "negative" in parts:
        figures |= _negative(det0, thr0, quick)
    if "sim" in parts:
        f, rows, sweep = _sim(det0, thr0, quick)
        figures |= f
        write_csv(out / "sim.csv", rows)
        write_csv(out / "threshold.csv", sweep)
    if "misses" in parts:
        f, rows = _misses(det, thr0, quick)
        figures |= f
        write_csv(out / "misses.csv", rows)
    if "transfer" in parts:
        figures |= _transfer(det, quick)
    if "steps" in parts:
        f, rows = _steps(det0, thr0, quick)
        figures |= f
        write_csv(out / "steps.csv", rows)
    if "background" in parts:
        f, rows = _background(det, quick)
        figures |= f
        write_csv(out / "background.csv", rows)
    if "speed" in parts:
        figures |= _speed(det)
    figures["targets"] = TARGETS
    write_json(out / "figures.json", figures)
    info = det.training_info_
    write_run_config(out, {"quick": quick, "parts": list(parts), "model": str(model.name),
                           "model_scanners": info.get("scanners"), "model_negative_topics": info.get("negative_topics"),
                           "detector": to_dict(det.config), "eval_seed": EVAL_SEED,
                           "seconds": time.perf_counter() - t0})
    if "sim" in parts:
        plot(out)
    return figures


def plot(results_dir: Path) -> list[Path]:
    plt = pyplot()
    rows = read_csv(Path(results_dir) / "threshold.csv")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for scanner in dict.fromkeys(r["scanner"] for r in rows):
        for ax, rooms, key in ((axes[0], "people", "recall_3m"), (axes[1], "empty", "false_people_per_scan")):
            sel = [r for r in rows if r["scanner"] == scanner and r["rooms"] == rooms]
            ax.plot([float(r["min_score"]) for r in sel], [float(r[key]) for r in sel], ".-", label=scanner)
    axes[0].axhline(0.85, color="k", lw=0.8, ls="--")
    axes[1].axhline(0.2, color="k", lw=0.8, ls="--")
    axes[0].set_ylabel("recall of walking people within 3 m")
    axes[1].set_ylabel("false people a scan, furnished empty rooms")
    for ax in axes:
        ax.set_xlabel("person score threshold (min_score)")
    axes[0].legend(fontsize=7)
    fig.suptitle("simulated scanner presets, rooms unseen in training")
    return [save_figure(fig, Path(results_dir) / "figures.png")]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer scans and simulated rooms")
    p.add_argument("--out", type=Path, default=None, help="results folder (default results/laser_real)")
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="laser model file (default: the shipped one)")
    p.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS), help="which figures (default all)")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    run(args.out or results_root() / "laser_real", args.quick, args.model, tuple(args.parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
