"""CLEAR-MOT and HOTA of people tracks against ground-truth tracks, on the floor plane.

CLEAR-MOT (Bernardin and Stiefelhagen 2008: MOTA, MOTP, identity switches, false positives,
misses, plus IDF1 and the mostly-tracked counts) comes from the ``motmetrics`` package
(py-motmetrics 1.4, the implementation the MOTChallenge tools use): a truth and a track
match when they are at most ``max_distance`` apart (0.75 m in the leg_tracker benchmarks).
MOTP here is the mean distance (m) of the matches, not a squared distance or an overlap.

HOTA (Luiten et al. 2021) is computed here, in :func:`hota`, with the point similarity
``max(0, 1 - d / max_distance)``: motmetrics 1.4 has no HOTA, and TrackEval's HOTA cannot
be imported without its dataset readers, which pull in OpenCV and pycocotools. The code
follows TrackEval's ``HOTA.eval_sequence`` (alphas 0.05 .. 0.95).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from lsn.errors import InputError

__all__ = ["MotFrame", "clear_mot", "distractor_matched", "hota"]


@dataclass(frozen=True)
class MotFrame:
    """Truth and tracks of one frame, in one frame of reference.

    Attributes
    ----------
    truth_ids : ndarray of shape (n,), int
    truth_xy : ndarray of shape (n, 2)
    track_ids : ndarray of shape (m,), int
    track_xy : ndarray of shape (m, 2)
    """

    truth_ids: np.ndarray
    truth_xy: np.ndarray
    track_ids: np.ndarray
    track_xy: np.ndarray

    @classmethod
    def of(cls, truth_ids: Any, truth_xy: Any, track_ids: Any, track_xy: Any) -> MotFrame:
        """A frame from lists or arrays (checked: one id per position, finite positions)."""
        ti = np.asarray(truth_ids, dtype=np.int64).reshape(-1)
        tx = np.asarray(truth_xy, dtype=np.float64).reshape(-1, 2)
        hi = np.asarray(track_ids, dtype=np.int64).reshape(-1)
        hx = np.asarray(track_xy, dtype=np.float64).reshape(-1, 2)
        if len(ti) != len(tx) or len(hi) != len(hx):
            raise InputError(f"MotFrame: {len(ti)} truth ids for {len(tx)} positions, {len(hi)} track ids for {len(hx)}")
        if not (np.isfinite(tx).all() and np.isfinite(hx).all()):
            raise InputError("MotFrame: positions must be finite")
        if len(set(ti.tolist())) != len(ti) or len(set(hi.tolist())) != len(hi):
            raise InputError("MotFrame: an id appears twice in one frame")
        return cls(ti, tx, hi, hx)


def _distances(f: MotFrame, max_distance: float) -> np.ndarray:
    d = np.linalg.norm(f.truth_xy[:, None, :] - f.track_xy[None, :, :], axis=2)
    return np.where(d <= max_distance, d, np.nan)


def distractor_matched(track_xy: np.ndarray, truth_xy: np.ndarray, distractor_xy: np.ndarray,
                       max_distance: float = 0.75) -> np.ndarray:
    """Which tracks a distractor takes (a person there but not counted: hidden, out of range), shape (m,) bool.

    TrackEval's MOTChallenge preprocessing: one Hungarian assignment of the tracks to the counted
    and the distractor people together, maximising the summed similarity ``1 - d / max_distance``
    (pairs farther than ``max_distance`` have none), so that no pair is bent to match one more;
    a track assigned to a distractor is then left out of the scoring, as the distractor is.
    """
    tr = np.asarray(track_xy, dtype=np.float64).reshape(-1, 2)
    people = np.concatenate([np.asarray(truth_xy, dtype=np.float64).reshape(-1, 2),
                             np.asarray(distractor_xy, dtype=np.float64).reshape(-1, 2)])
    n_truth = len(people) - len(np.asarray(distractor_xy).reshape(-1, 2))
    out = np.zeros(len(tr), dtype=bool)
    if not len(tr) or len(people) == n_truth:
        return out
    sim = np.maximum(0.0, 1.0 - np.linalg.norm(tr[:, None, :] - people[None, :, :], axis=2) / max_distance)
    rows, cols = linear_sum_assignment(-sim)
    taken = (sim[rows, cols] > 0) & (cols >= n_truth)
    out[rows[taken]] = True
    return out


def clear_mot(frames: Sequence[MotFrame], max_distance: float = 0.75) -> dict[str, float]:
    """CLEAR-MOT over a sequence (motmetrics).

    Parameters
    ----------
    frames : sequence of MotFrame
    max_distance : float
        Largest distance (m) of a truth-track match.

    Returns
    -------
    dict
        ``mota``, ``motp`` (mean match distance, m), ``id_switches``, ``false_positives``, ``misses``,
        ``matches`` (truths found by the same track as before; an identity switch is counted apart), ``truths`` (truth instances), ``tracks`` (track instances), ``precision``,
        ``recall``, ``idf1``, ``fragmentations``, ``mostly_tracked``, ``mostly_lost``, ``truth_ids``,
        ``frames``.
    """
    import motmetrics as mm  # lazy: pandas is slow to import

    if not (np.isfinite(max_distance) and max_distance > 0):
        raise InputError(f"max_distance must be a positive number, got {max_distance}")
    acc = mm.MOTAccumulator(auto_id=True)
    for f in frames:
        acc.update(f.truth_ids.tolist(), f.track_ids.tolist(), _distances(f, max_distance))
    names = ["mota", "motp", "num_switches", "num_false_positives", "num_misses", "num_matches", "num_objects",
             "num_predictions", "precision", "recall", "idf1", "num_fragmentations", "mostly_tracked", "mostly_lost",
             "num_unique_objects", "num_frames"]
    summary = mm.metrics.create().compute(acc, metrics=names, name="seq")
    row = {k: summary[k].iloc[0] for k in names}
    out_names = {"num_switches": "id_switches", "num_false_positives": "false_positives", "num_misses": "misses",
                 "num_matches": "matches", "num_objects": "truths", "num_predictions": "tracks",
                 "num_fragmentations": "fragmentations", "num_unique_objects": "truth_ids", "num_frames": "frames"}
    out: dict[str, float] = {}
    for k, v in row.items():
        v = float(v)
        out[out_names.get(k, k)] = int(v) if k.startswith("num_") or k.startswith("mostly") else v
    if not out["truths"]:  # motmetrics gives -inf MOTA without truth; say "undefined"
        out["mota"] = float("nan")
    return out


def hota(frames: Sequence[MotFrame], max_distance: float = 0.75) -> dict[str, float]:
    """HOTA, DetA, AssA and LocA averaged over alpha = 0.05 .. 0.95 (TrackEval's definition).

    The similarity of a truth and a track ``d`` metres apart is ``max(0, 1 - d / max_distance)``.

    Returns
    -------
    dict
        ``hota``, ``deta``, ``assa``, ``loca`` (each the mean over the 19 alphas) and ``hota_0``
        (HOTA at the lowest alpha).
    """
    alphas = np.arange(0.05, 0.99, 0.05)
    gt_keys = sorted({int(i) for f in frames for i in f.truth_ids})
    tr_keys = sorted({int(i) for f in frames for i in f.track_ids})
    n_gt_det = sum(len(f.truth_ids) for f in frames)
    n_tr_det = sum(len(f.track_ids) for f in frames)
    if n_gt_det == 0 or n_tr_det == 0:
        return {"hota": 0.0, "deta": 0.0, "assa": 0.0, "loca": 1.0, "hota_0": 0.0}
    gmap = {k: i for i, k in enumerate(gt_keys)}
    tmap = {k: i for i, k in enumerate(tr_keys)}
    gids = [np.array([gmap[int(i)] for i in f.truth_ids], dtype=np.int64) for f in frames]
    tids = [np.array([tmap[int(i)] for i in f.track_ids], dtype=np.int64) for f in frames]
    sims = []
    for f in frames:
        d = np.linalg.norm(f.truth_xy[:, None, :] - f.track_xy[None, :, :], axis=2)
        sims.append(np.maximum(0.0, 1.0 - d / max_distance))
    # global alignment between ids (TrackEval HOTA, first loop)
    potential = np.zeros((len(gt_keys), len(tr_keys)))
    gt_count = np.zeros((len(gt_keys), 1))
    tr_count = np.zeros((1, len(tr_keys)))
    for g, t, s in zip(gids, tids, sims):
        denom = s.sum(0)[None, :] + s.sum(1)[:, None] - s
        iou = np.zeros_like(s)
        mask = denom > np.finfo(float).eps
        iou[mask] = s[mask] / denom[mask]
        potential[g[:, None], t[None, :]] += iou
        gt_count[g] += 1
        tr_count[0, t] += 1
    align = potential / (gt_count + tr_count - potential)
    tp = np.zeros(len(alphas))
    fn = np.zeros(len(alphas))
    fp = np.zeros(len(alphas))
    loc = np.zeros(len(alphas))
    matches = [np.zeros_like(potential) for _ in alphas]
    for g, t, s in zip(gids, tids, sims):
        if len(g) == 0:
            fp += len(t)
            continue
        if len(t) == 0:
            fn += len(g)
            continue
        score = align[g[:, None], t[None, :]] * s
        rows, cols = linear_sum_assignment(-score)
        for a, alpha in enumerate(alphas):
            ok = s[rows, cols] >= alpha - np.finfo(float).eps
            r, c = rows[ok], cols[ok]
            n = len(r)
            tp[a] += n
            fn[a] += len(g) - n
            fp[a] += len(t) - n
            if n:
                loc[a] += s[r, c].sum()
                matches[a][g[r], t[c]] += 1
    assa = np.zeros(len(alphas))
    for a in range(len(alphas)):
        m = matches[a]
        ass = m / np.maximum(1, gt_count + tr_count - m)
        assa[a] = np.sum(m * ass) / np.maximum(1, tp[a])
    deta = tp / np.maximum(1, tp + fn + fp)
    h = np.sqrt(deta * assa)
    loca = np.maximum(1e-10, loc) / np.maximum(1e-10, tp)
    return {"hota": float(h.mean()), "deta": float(deta.mean()), "assa": float(assa.mean()),
            "loca": float(loca.mean()), "hota_0": float(h[0])}
