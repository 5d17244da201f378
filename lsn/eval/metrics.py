"""Detection counts, precision / recall / F1 and precision-recall curves."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError


@dataclass
class DetectionCounts:
    """Running totals of true positives, false positives and false negatives over frames."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    frames: int = 0

    def add(self, tp: int, fp: int, fn: int) -> None:
        """Add one frame's counts."""
        self.tp += int(tp)
        self.fp += int(fp)
        self.fn += int(fn)
        self.frames += 1

    @property
    def recall(self) -> float:
        """Detection rate: tp / (tp + fn); NaN without any truth."""
        n = self.tp + self.fn
        return self.tp / n if n else float("nan")

    @property
    def precision(self) -> float:
        """tp / (tp + fp); NaN without any detection."""
        n = self.tp + self.fp
        return self.tp / n if n else float("nan")

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r > 0 else float("nan")

    @property
    def fp_per_frame(self) -> float:
        return self.fp / self.frames if self.frames else float("nan")

    def as_dict(self) -> dict[str, float]:
        return {
            "tp": self.tp, "fp": self.fp, "fn": self.fn, "frames": self.frames,
            "recall": self.recall, "precision": self.precision, "f1": self.f1,
            "fp_per_frame": self.fp_per_frame,
        }


def precision_recall_f1(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[float, float, float]:
    """Precision, recall and F1 of binary predictions (1 = positive)."""
    y_true = np.asarray(y_true).astype(bool)
    y_pred = np.asarray(y_pred).astype(bool)
    if y_true.shape != y_pred.shape:
        raise InputError(f"y_true shape {y_true.shape} != y_pred shape {y_pred.shape}")
    tp = int(np.sum(y_true & y_pred))
    fp = int(np.sum(~y_true & y_pred))
    fn = int(np.sum(y_true & ~y_pred))
    p = tp / (tp + fp) if tp + fp else float("nan")
    r = tp / (tp + fn) if tp + fn else float("nan")
    f = 2 * p * r / (p + r) if (tp + fp and tp + fn and p + r > 0) else float("nan")
    return p, r, f


def pr_curve(y_true: np.ndarray, scores: np.ndarray) -> dict[str, np.ndarray | float]:
    """Precision-recall curve over every decision threshold, and the maximum F1 on it.

    Returns a dict with ``precision``, ``recall``, ``thresholds`` (arrays, thresholds
    decreasing) and ``max_f1``, ``max_f1_threshold``.
    """
    y_true = np.asarray(y_true).astype(bool)
    scores = np.asarray(scores, dtype=np.float64)
    if y_true.shape != scores.shape or y_true.ndim != 1:
        raise InputError(f"y_true and scores must be 1-D of one length, got {y_true.shape} and {scores.shape}")
    if not y_true.any():
        raise InputError("pr_curve needs at least one positive sample")
    order = np.argsort(-scores, kind="stable")
    s, t = scores[order], y_true[order]
    # Keep the last index of every distinct score: thresholds are "score >= s".
    last = np.r_[np.nonzero(np.diff(s))[0], len(s) - 1]
    tp = np.cumsum(t)[last]
    fp = np.cumsum(~t)[last]
    precision = tp / (tp + fp)
    recall = tp / t.sum()
    f1 = np.where(precision + recall > 0, 2 * precision * recall / np.maximum(precision + recall, 1e-12), 0.0)
    best = int(np.argmax(f1))
    return {
        "precision": precision, "recall": recall, "thresholds": s[last],
        "max_f1": float(f1[best]), "max_f1_threshold": float(s[last][best]),
    }
