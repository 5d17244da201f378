"""One-to-one matching of detected to true positions (Hungarian assignment within a radius)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from lsn.errors import InputError


@dataclass(frozen=True)
class MatchResult:
    """Outcome of matching detections to ground truth in one frame.

    Attributes
    ----------
    pairs : ndarray of shape (n_matches, 2), int
        (detection index, truth index) of each match.
    unmatched_detections : ndarray of int
        Indices of detections matched to nothing (false positives).
    unmatched_truths : ndarray of int
        Indices of truths matched to nothing (false negatives).
    distances : ndarray of shape (n_matches,)
        Distance of each matched pair.
    """

    pairs: np.ndarray
    unmatched_detections: np.ndarray
    unmatched_truths: np.ndarray
    distances: np.ndarray

    @property
    def n_true_positives(self) -> int:
        return int(len(self.pairs))

    @property
    def n_false_positives(self) -> int:
        return int(len(self.unmatched_detections))

    @property
    def n_false_negatives(self) -> int:
        return int(len(self.unmatched_truths))


def _as_points(name: str, a: np.ndarray | list, dims: int | None) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, dims or 2))
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InputError(f"{name} must have shape (n, 2) or (n, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf")
    return arr


def match_positions(
    detections: np.ndarray | list,
    truths: np.ndarray | list,
    max_distance: float,
    *,
    dims: int = 2,
) -> MatchResult:
    """Match detections to truths one to one, minimising total distance, within ``max_distance``.

    Parameters
    ----------
    detections : array of shape (n_det, 2) or (n_det, 3)
    truths : array of shape (n_true, 2) or (n_true, 3)
    max_distance : float
        Pairs farther apart than this are never matched (e.g. 0.5 m on the floor).
    dims : int
        Number of leading coordinates compared: 2 compares on the floor (x, y), 3 in space.

    Returns
    -------
    MatchResult
    """
    if not (np.isfinite(max_distance) and max_distance > 0):
        raise InputError(f"max_distance must be a positive number, got {max_distance}")
    det = _as_points("detections", detections, dims)[:, :dims]
    tru = _as_points("truths", truths, dims)[:, :dims]
    if len(det) == 0 or len(tru) == 0:
        return MatchResult(
            np.zeros((0, 2), dtype=int), np.arange(len(det)), np.arange(len(tru)), np.zeros(0)
        )
    dist = np.linalg.norm(det[:, None, :] - tru[None, :, :], axis=2)
    # Forbidden pairs get a cost larger than any admissible assignment could total.
    big = max_distance * (len(det) + len(tru) + 1) * 10.0
    cost = np.where(dist <= max_distance, dist, big)
    rows, cols = linear_sum_assignment(cost)
    ok = dist[rows, cols] <= max_distance
    rows, cols = rows[ok], cols[ok]
    pairs = np.column_stack([rows, cols]).astype(int)
    return MatchResult(
        pairs=pairs,
        unmatched_detections=np.setdiff1d(np.arange(len(det)), rows),
        unmatched_truths=np.setdiff1d(np.arange(len(tru)), cols),
        distances=dist[rows, cols],
    )
