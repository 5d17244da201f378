"""CLEAR-MOT and HOTA of people tracks against ground-truth tracks, on the floor plane.

CLEAR-MOT (Bernardin and Stiefelhagen 2008: MOTA, MOTP, identity switches, false positives,
misses, fragmentations and the mostly-tracked counts) is computed here, in :func:`clear_mot`,
as TrackEval's ``CLEAR.eval_sequence`` does (the official MOTChallenge code): each frame one
Hungarian assignment within ``max_distance`` (0.75 m in the leg_tracker benchmarks) that first
keeps the matches of the previous frame and then maximises the summed similarity
``1 - d / max_distance``; an identity switch is a truth matched to another track than the last
one it had. Not py-motmetrics' accumulator (1.4): it carries a truth's last match over from any
earlier frame, not only the previous one, and in truth order, so a person's match of long ago
took the track from the person it had followed the frame before, and the two were counted as
switching tracks twice (its open issues #41 and #132; the RGB-D validation sequence
``rgbd_walking_8`` of seed 201, frames 49-52). IDF1, a global assignment of truth ids to track
ids, still comes from motmetrics. MOTP here is the mean distance (m) of the matches, not a
squared distance or an overlap.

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
    """Which tracks are on a distractor (a person there but not counted: hidden, out of range), shape (m,) bool.

    A track is on the person nearest to it, counted or not: it is on a distractor when one lies within
    ``max_distance`` of it and no counted person is nearer. Such a track is left out of the scoring,
    as the distractor is. Two other rules were tried on the simulated sequences and each removed or
    kept the wrong track:

    * counted people first, the distractors matched to what is left (the rule of KITTI's
      don't-care regions): a track on a hidden person was given to a counted person up to 0.75 m away,
      and the counted person's own track, born a few frames later, counted as an identity switch;
    * one assignment over the counted people and the distractors together (TrackEval's MOTChallenge
      preprocessing): a track 0.11 m from a counted person was given to a hidden one 0.52 m away,
      because a duplicate track on the counted person then matched it, and its removal made two
      switches (RGB-D validation sequence ``rgbd_walking_4`` of seed 301, frames 64-67).
    """
    tr = np.asarray(track_xy, dtype=np.float64).reshape(-1, 2)
    truth = np.asarray(truth_xy, dtype=np.float64).reshape(-1, 2)
    hidden = np.asarray(distractor_xy, dtype=np.float64).reshape(-1, 2)
    if not len(tr) or not len(hidden):
        return np.zeros(len(tr), dtype=bool)
    to_hidden = np.linalg.norm(tr[:, None, :] - hidden[None, :, :], axis=2).min(axis=1)
    to_truth = (np.linalg.norm(tr[:, None, :] - truth[None, :, :], axis=2).min(axis=1) if len(truth)
                else np.full(len(tr), np.inf))
    return (to_hidden <= max_distance) & (to_hidden < to_truth)


def clear_mot(frames: Sequence[MotFrame], max_distance: float = 0.75) -> dict[str, float]:
    """CLEAR-MOT over a sequence (TrackEval's definition, see the module docstring).

    Parameters
    ----------
    frames : sequence of MotFrame
    max_distance : float
        Largest distance (m) of a truth-track match.

    Returns
    -------
    dict
        ``mota``, ``motp`` (mean match distance, m), ``id_switches``, ``false_positives``, ``misses``,
        ``matches`` (truths found by the same track as before; an identity switch is counted apart), ``truths``
        (truth instances), ``tracks`` (track instances), ``precision``, ``recall``, ``idf1`` (motmetrics),
        ``fragmentations``, ``mostly_tracked`` (found in more than 80 % of their frames), ``mostly_lost`` (in
        under 20 %), ``truth_ids``, ``frames``.
    """
    if not (np.isfinite(max_distance) and max_distance > 0):
        raise InputError(f"max_distance must be a positive number, got {max_distance}")
    last: dict[int, int] = {}  # truth id -> the track it was last matched to, in any frame
    before: dict[int, int] = {}  # ... in the previous frame
    seen: dict[int, int] = {}  # truth id -> frames it is in
    found: dict[int, int] = {}  # ... frames it was matched in
    runs: dict[int, int] = {}  # ... stretches of frames it was matched in
    tp = fp = fn = switches = 0
    dist_sum = 0.0
    for f in frames:
        g, t = f.truth_ids, f.track_ids
        for i in g.tolist():
            seen[i] = seen.get(i, 0) + 1
        now: dict[int, int] = {}
        if len(g) and len(t):
            d = _distances(f, max_distance)
            valid = np.isfinite(d)
            prev = np.array([before.get(int(a), np.nan) for a in g])  # NaN: no match in the previous frame
            kept = prev[:, None] == t[None, :]
            score = np.where(valid, 1000.0 * kept + (1.0 - d / max_distance) + 1e-6, 0.0)
            rows, cols = linear_sum_assignment(-score)
            ok = valid[rows, cols]
            for r, c in zip(rows[ok].tolist(), cols[ok].tolist()):
                a, b = int(g[r]), int(t[c])
                switches += a in last and last[a] != b
                last[a] = now[a] = b
                found[a] = found.get(a, 0) + 1
                runs[a] = runs.get(a, 0) + (a not in before)
                dist_sum += float(d[r, c])
        tp += len(now)
        fn += len(g) - len(now)
        fp += len(t) - len(now)
        before = now
    truths = tp + fn
    ratio = np.array([found.get(i, 0) / n for i, n in seen.items()])
    return {
        "mota": 1.0 - (fn + fp + switches) / truths if truths else float("nan"),
        "motp": dist_sum / tp if tp else float("nan"),
        "id_switches": switches, "false_positives": fp, "misses": fn, "matches": tp - switches,
        "truths": truths, "tracks": tp + fp,
        "precision": tp / (tp + fp) if tp + fp else float("nan"), "recall": tp / truths if truths else float("nan"),
        "idf1": _idf1(frames, max_distance),
        "fragmentations": int(sum(max(n - 1, 0) for n in runs.values())),
        "mostly_tracked": int(np.sum(ratio > 0.8)), "mostly_lost": int(np.sum(ratio < 0.2)),
        "truth_ids": len(seen), "frames": len(frames),
    }


def _idf1(frames: Sequence[MotFrame], max_distance: float) -> float:
    """IDF1 (Ristani et al. 2016) of the sequence, from motmetrics' identity metrics."""
    import motmetrics as mm  # lazy: pandas is slow to import

    acc = mm.MOTAccumulator(auto_id=True)
    for f in frames:
        acc.update(f.truth_ids.tolist(), f.track_ids.tolist(), _distances(f, max_distance))
    return float(mm.metrics.create().compute(acc, metrics=["idf1"], name="seq")["idf1"].iloc[0])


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
