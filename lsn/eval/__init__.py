"""Evaluation: matching detections to ground truth, detection metrics, PR curves."""

from lsn.eval.matching import MatchResult, match_positions
from lsn.eval.metrics import DetectionCounts, pr_curve, precision_recall_f1

__all__ = ["DetectionCounts", "MatchResult", "match_positions", "pr_curve", "precision_recall_f1"]
