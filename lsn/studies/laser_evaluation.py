"""Evaluation helpers of the laser studies: grouped folds, scores, balanced sets, people on a benchmark bag."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lsn.errors import InputError
from lsn.eval.matching import match_positions
from lsn.eval.metrics import DetectionCounts, pr_curve
from lsn.laser.data import ClusterSet


def block_folds(cs: ClusterSet, n_folds: int, block: int, rng: np.random.Generator) -> np.ndarray:
    """Fold of every cluster for k-fold cross-validation that never splits neighbouring scans.

    Scans are cut into blocks of ``block`` consecutive scans per source; whole blocks are
    dealt to folds at random (stratified by whether a block holds legs), so near-copies
    of a scan never sit on both sides of a split.

    Returns
    -------
    ndarray of shape (len(cs),), int in 0 .. n_folds - 1
    """
    if n_folds < 2 or block < 1:
        raise InputError(f"block_folds needs n_folds >= 2 and block >= 1, got {n_folds}, {block}")
    key = cs.group.astype(np.int64) * 1_000_000 + cs.scan // block
    uniq, inv = np.unique(key, return_inverse=True)
    has_leg = np.zeros(uniq.size, dtype=bool)
    np.logical_or.at(has_leg, inv, cs.y == 1)
    fold_of_block = np.empty(uniq.size, dtype=np.int64)
    for flag in (True, False):
        idx = np.flatnonzero(has_leg == flag)
        rng.shuffle(idx)
        fold_of_block[idx] = np.arange(idx.size) % n_folds
    return fold_of_block[inv]


def binary_scores(y: np.ndarray, scores: np.ndarray, threshold: float) -> dict[str, float]:
    """Accuracy, precision, recall, F1 (of the leg class), balanced accuracy, the contingency counts and max F1."""
    y = np.asarray(y).astype(bool)
    pred = np.asarray(scores) >= threshold
    tp, fp = int(np.sum(pred & y)), int(np.sum(pred & ~y))
    fn, tn = int(np.sum(~pred & y)), int(np.sum(~pred & ~y))
    p = tp / (tp + fp) if tp + fp else float("nan")
    r = tp / (tp + fn) if tp + fn else float("nan")
    f1 = 2 * p * r / (p + r) if tp else 0.0
    tnr = tn / (tn + fp) if tn + fp else float("nan")
    return {
        "n": int(y.size), "positives": int(y.sum()), "tp": tp, "fp": fp, "fn": fn, "tn": tn,
        "accuracy": (tp + tn) / max(y.size, 1), "precision": p, "recall": r, "f1": f1,
        "balanced_accuracy": 0.5 * (r + tnr), "max_f1": pr_curve(y, scores)["max_f1"] if y.any() else float("nan"),
    }


def weighted_scores(y: np.ndarray, scores: np.ndarray, threshold: float) -> dict[str, float]:
    """Weka-style class-weighted precision, recall and F1 (the averages the paper's Table 4 reports)."""
    y = np.asarray(y).astype(bool)
    pred = np.asarray(scores) >= threshold
    out = {}
    vals = []
    for cls in (True, False):
        tp = np.sum((pred == cls) & (y == cls))
        fp = np.sum((pred == cls) & (y != cls))
        fn = np.sum((pred != cls) & (y == cls))
        p = tp / (tp + fp) if tp + fp else 0.0
        r = tp / (tp + fn) if tp + fn else 0.0
        f = 2 * p * r / (p + r) if p + r else 0.0
        vals.append((np.sum(y == cls), p, r, f))
    n = sum(v[0] for v in vals)
    for i, name in enumerate(("precision", "recall", "f1")):
        out[f"weighted_{name}"] = float(sum(v[0] * v[i + 1] for v in vals) / max(n, 1))
    return out


def remove_near_duplicates(X: np.ndarray, eps: float, rng: np.random.Generator) -> np.ndarray:
    """Indices of rows of ``X`` left after removing near duplicates: one row per grid cell of side ``eps``.

    Features are standardised (zero mean, unit variance per column) and quantised to a grid
    of cell size ``eps``; of the rows sharing a cell one, drawn at random, is kept.
    """
    X = np.asarray(X, dtype=np.float64)
    if X.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    if not eps > 0:
        raise InputError(f"eps must be > 0, got {eps}")
    sd = X.std(axis=0)
    Z = (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0)
    cells = np.floor(Z / eps).astype(np.int64)
    order = rng.permutation(X.shape[0])
    _, first = np.unique(cells[order], axis=0, return_index=True)
    return np.sort(order[first])


def balanced_subset(cs: ClusterSet, eps: float, rng: np.random.Generator) -> ClusterSet:
    """The paper's balanced set: near-duplicate clusters removed, then as many negatives as positives (drawn at random)."""
    pos = np.flatnonzero(cs.y == 1)
    neg = np.flatnonzero(cs.y == 0)
    pos = pos[remove_near_duplicates(cs.X[pos], eps, rng)]
    neg = neg[remove_near_duplicates(cs.X[neg], eps, rng)]
    n = min(pos.size, neg.size)
    pos = rng.choice(pos, n, replace=False) if pos.size > n else pos
    neg = rng.choice(neg, n, replace=False) if neg.size > n else neg
    mask = np.zeros(len(cs), dtype=bool)
    mask[pos] = True
    mask[neg] = True
    return cs.subset(mask)


def people_counts(
    detections: Sequence[Any],
    truths: Sequence[list[tuple[int, np.ndarray]]],
    radius: float,
    min_score: float = 0.0,
    count_fp: str = "annotated",
) -> DetectionCounts:
    """Hungarian-matched people counts over a recording.

    Parameters
    ----------
    detections : sequence of LaserDetection
    truths : sequence of list of (id, xy)
        Annotated people of each scan.
    radius : float
        Match radius (m).
    min_score : float
        People scoring less are ignored.
    count_fp : {"annotated", "all", "none"}
        Where false positives count: only in scans with an annotation ("annotated": only the
        followed person is annotated there, so other real people also count as FP), in every
        scan ("all"), or nowhere ("none").
    """
    if count_fp not in ("annotated", "all", "none"):
        raise InputError(f"count_fp must be 'annotated', 'all' or 'none', got {count_fp!r}")
    counts = DetectionCounts()
    for det, tru in zip(detections, truths, strict=True):
        keep = det.people.scores >= min_score
        pts = det.people.positions[keep]
        gt = np.array([xy for _, xy in tru]).reshape(-1, 2)
        m = match_positions(pts, gt, radius)
        fp = m.n_false_positives
        if count_fp == "none" or (count_fp == "annotated" and len(gt) == 0):
            fp = 0
        counts.add(m.n_true_positives, fp, m.n_false_negatives)
    return counts
