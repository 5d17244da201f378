"""People from legs: pair leg detections of one scan into people.

Two ways, the first when the detector holds a person model (the shipped one does):

* **Person model** (:func:`person_candidates`, :func:`select_people`). Every cluster whose leg
  score reaches ``candidate_score`` may be a person's leg. Hypotheses are every pair of such
  clusters closer than ``max_pair_distance`` (a person at their midpoint) and, as
  ``single_leg`` allows, every such cluster alone (the other leg hidden or merged into it).
  Each hypothesis is described by :data:`PERSON_FEATURES` (its leg scores, the legs' spacing
  and widths, its range, occlusion, and how many other clusters and leg-like clusters stand
  around it: four chair legs in a square are not a person) and scored by a classifier trained
  on out-of-fold leg scores, so the person score estimates the probability of a person.
  Hypotheses below ``min_score`` go; of hypotheses that share a leg or lie closer than
  ``nms_distance`` only the best is kept, and of two lone legs closer than ``lone_nms_distance``
  (a stride: two legs of one walker 0.5 m apart scored 0.9 each as lone legs and above their
  pair, and were reported as two people) only the better. A lone leg is a person only when the
  evidence is strong: a high leg score, a width of two merged legs, nothing leg-like around it.
* **Rule** (:func:`pair_legs`, :func:`pair_legs_batch`), for detectors fitted without people.
  Two legs (score at the classifier's threshold) closer than ``max_pair_distance`` form a
  person at their midpoint with the mean of their scores; legs pair closest first, each
  once. A leg left alone becomes a person by ``single_leg``: ``"never"``, ``"occluded"``
  (only when the beam beside the cluster returned from nearer) or ``"always"``, its score
  multiplied by ``single_leg_factor``. People below ``min_score`` go.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError


@dataclass(frozen=True)
class PairingConfig:
    """How legs become people."""

    max_pair_distance: float = field(0.6, description="largest distance (m) between the two legs of one person")
    single_leg: Literal["never", "occluded", "always"] = field(
        "always", description="when a leg without a partner is a person: 'never', 'occluded' or 'always'"
    )
    single_leg_factor: float = field(0.5, description="rule: score multiplier of a one-leg person")
    min_score: float = field(
        0.5, description="people whose person score is lower are dropped (`lsn detect laser --threshold`); with "
        "a person model the score is a probability, so 0.5 keeps people more likely there than not")
    candidate_score: float = field(
        0.2, description="person model: clusters whose leg score reaches this may be a person's leg")
    nms_distance: float = field(
        0.4, description="person model: of people closer than this (m) or sharing a leg only the best is kept")
    lone_nms_distance: float = field(
        0.7, description="person model: of two one-leg people closer than this (m) only the better is kept: they are "
        "more likely one person's two legs, a stride apart (at most nms_distance: as any two people)")
    context_radius: float = field(
        0.8, description="person model: other clusters within this distance (m) of a person describe its "
        "surroundings (furniture legs stand in groups)")

    def __post_init__(self) -> None:
        if not self.max_pair_distance > 0:
            raise InputError(f"PairingConfig.max_pair_distance must be > 0, got {self.max_pair_distance}")
        if self.single_leg not in ("never", "occluded", "always"):
            raise InputError(f"PairingConfig.single_leg must be 'never', 'occluded' or 'always', got {self.single_leg!r}")
        if not 0.0 <= self.single_leg_factor <= 1.0:
            raise InputError(f"PairingConfig.single_leg_factor must lie in [0, 1], got {self.single_leg_factor}")
        if not 0.0 <= self.min_score <= 1.0:
            raise InputError(f"PairingConfig.min_score must lie in [0, 1], got {self.min_score}")
        if not 0.0 <= self.candidate_score <= 1.0:
            raise InputError(f"PairingConfig.candidate_score must lie in [0, 1], got {self.candidate_score}")
        if not self.nms_distance >= 0:
            raise InputError(f"PairingConfig.nms_distance must be >= 0, got {self.nms_distance}")
        if not self.lone_nms_distance >= 0:
            raise InputError(f"PairingConfig.lone_nms_distance must be >= 0, got {self.lone_nms_distance}")
        if not self.context_radius > 0:
            raise InputError(f"PairingConfig.context_radius must be > 0, got {self.context_radius}")


@dataclass(frozen=True)
class People:
    """People found in one scan.

    Attributes
    ----------
    positions : ndarray of shape (n_people, 2)
        x, y in the laser frame.
    scores : ndarray of shape (n_people,)
    legs : ndarray of shape (n_people, 2), int
        Indices (into the scan's legs) of the two legs; the second is -1 for a one-leg person.
    """

    positions: np.ndarray
    scores: np.ndarray
    legs: np.ndarray

    def __len__(self) -> int:
        return int(self.scores.shape[0])


def pair_legs(
    positions: np.ndarray,
    scores: np.ndarray,
    config: PairingConfig,
    occluded: np.ndarray | None = None,
) -> People:
    """Pair the legs of one scan into people.

    Parameters
    ----------
    positions : ndarray of shape (n_legs, 2)
        Leg positions (laser frame).
    scores : ndarray of shape (n_legs,)
        Leg scores in [0, 1].
    config : PairingConfig
    occluded : ndarray of shape (n_legs,), bool, optional
        Whether each leg is occluded on a side (needed for ``single_leg="occluded"``).

    Returns
    -------
    People
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    sc = np.asarray(scores, dtype=np.float64).reshape(-1)
    if sc.shape[0] != pos.shape[0]:
        raise InputError(f"pair_legs: {pos.shape[0]} positions but {sc.shape[0]} scores")
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(sc))):
        raise InputError("pair_legs: positions and scores must be finite")
    n = pos.shape[0]
    if n == 0:
        return People(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2), dtype=np.int64))
    if occluded is None:
        occ = np.zeros(n, dtype=bool)
    else:
        occ = np.asarray(occluded, dtype=bool).reshape(-1)
        if occ.shape[0] != n:
            raise InputError(f"pair_legs: {n} legs but {occ.shape[0]} occlusion flags")
    used = np.zeros(n, dtype=bool)
    pairs: list[tuple[int, int]] = []
    if n > 1:
        d = np.hypot(pos[:, None, 0] - pos[None, :, 0], pos[:, None, 1] - pos[None, :, 1])
        iu, ju = np.triu_indices(n, 1)
        dd = d[iu, ju]
        ok = dd <= config.max_pair_distance
        order = np.argsort(dd[ok], kind="stable")
        for i, j in zip(iu[ok][order], ju[ok][order]):
            if not used[i] and not used[j]:
                used[i] = used[j] = True
                pairs.append((int(i), int(j)))
    out_pos, out_sc, out_legs = [], [], []
    for i, j in pairs:
        out_pos.append(0.5 * (pos[i] + pos[j]))
        out_sc.append(0.5 * (sc[i] + sc[j]))
        out_legs.append((i, j))
    if config.single_leg != "never":
        for i in np.flatnonzero(~used):
            if config.single_leg == "occluded" and not occ[i]:
                continue
            out_pos.append(pos[i])
            out_sc.append(sc[i] * config.single_leg_factor)
            out_legs.append((int(i), -1))
    if not out_sc:
        return People(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2), dtype=np.int64))
    p = np.asarray(out_pos)
    s = np.asarray(out_sc)
    lg = np.asarray(out_legs, dtype=np.int64)
    keep = s >= config.min_score
    order = np.argsort(-s[keep], kind="stable")
    return People(p[keep][order], s[keep][order], lg[keep][order])


def _scan_pairs(scan: np.ndarray, bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every pair (i < j) of items of one scan; ``scan`` non-decreasing, ``bounds`` its scan offsets."""
    n = scan.shape[0]
    size = np.diff(bounds)[scan]  # items in each item's scan
    n_after = bounds[scan] + size - 1 - np.arange(n)  # items after i in its scan
    ii = np.repeat(np.arange(n), n_after)
    jj = ii + 1 + (np.arange(ii.size) - np.repeat(np.cumsum(n_after) - n_after, n_after))
    return ii, jj


def pair_legs_batch(
    positions: np.ndarray,
    scores: np.ndarray,
    scan: np.ndarray,
    n_scans: int,
    config: PairingConfig,
    occluded: np.ndarray | None = None,
) -> list[People]:
    """:func:`pair_legs` for the legs of many scans at once (the same result, vectorised).

    Closest-first greedy pairing equals repeatedly pairing mutual nearest neighbours
    (a mutual nearest pair is never beaten by a closer pair sharing a leg), which is
    done here for all scans together.

    Parameters
    ----------
    positions : ndarray of shape (n_legs, 2)
    scores : ndarray of shape (n_legs,)
    scan : ndarray of shape (n_legs,), int
        Scan index of each leg, non-decreasing, in ``0 .. n_scans - 1``.
    n_scans : int
    config : PairingConfig
    occluded : ndarray of shape (n_legs,), bool, optional

    Returns
    -------
    list of People, one per scan
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    sc = np.asarray(scores, dtype=np.float64).reshape(-1)
    scan = np.asarray(scan, dtype=np.int64).reshape(-1)
    n = pos.shape[0]
    if sc.shape[0] != n or scan.shape[0] != n:
        raise InputError(f"pair_legs_batch: {n} positions, {sc.shape[0]} scores, {scan.shape[0]} scan indices")
    if n and (np.any(np.diff(scan) < 0) or scan[0] < 0 or scan[-1] >= n_scans):
        raise InputError("pair_legs_batch: scan indices must be non-decreasing and below n_scans")
    occ = np.zeros(n, dtype=bool) if occluded is None else np.asarray(occluded, dtype=bool).reshape(-1)
    # All within-scan leg pairs (i < j) closer than the limit.
    bounds = np.searchsorted(scan, np.arange(n_scans + 1))
    ii, jj = _scan_pairs(scan, bounds)
    dd = np.hypot(pos[ii, 0] - pos[jj, 0], pos[ii, 1] - pos[jj, 1])
    ok = dd <= config.max_pair_distance
    ii, jj, dd = ii[ok], jj[ok], dd[ok]
    partner = np.full(n, -1, dtype=np.int64)
    while ii.size:
        # Each leg's nearest candidate (ties broken by the pair's order).
        pidx = np.arange(ii.size)
        ends = np.concatenate([ii, jj])
        idx = np.concatenate([pidx, pidx])
        order = np.lexsort((idx, np.concatenate([dd, dd]), ends))  # by leg, then distance, then pair order
        ends, idx = ends[order], idx[order]
        head = np.ones(ends.size, dtype=bool)
        head[1:] = ends[1:] != ends[:-1]
        best_of = np.full(n, -1, dtype=np.int64)
        best_of[ends[head]] = idx[head]
        mutual = (best_of[ii] == np.arange(ii.size)) & (best_of[jj] == np.arange(ii.size))
        if not mutual.any():
            break
        partner[ii[mutual]] = jj[mutual]
        partner[jj[mutual]] = ii[mutual]
        keep = (partner[ii] < 0) & (partner[jj] < 0)
        ii, jj, dd = ii[keep], jj[keep], dd[keep]
    # People: pairs (i < partner) and, by the rule, single legs.
    pi = np.flatnonzero(partner > np.arange(n))
    pj = partner[pi]
    p_pos = 0.5 * (pos[pi] + pos[pj])
    p_sc = 0.5 * (sc[pi] + sc[pj])
    p_legs = np.column_stack([pi, pj])
    if config.single_leg == "never":
        si = np.zeros(0, dtype=np.int64)
    else:
        alone = partner < 0
        if config.single_leg == "occluded":
            alone &= occ
        si = np.flatnonzero(alone)
    all_pos = np.concatenate([p_pos, pos[si]])
    all_sc = np.concatenate([p_sc, sc[si] * config.single_leg_factor])
    all_legs = np.concatenate([p_legs, np.column_stack([si, np.full(si.size, -1)])]).astype(np.int64)
    all_scan = np.concatenate([scan[pi], scan[si]])
    keep = all_sc >= config.min_score
    all_pos, all_sc, all_legs, all_scan = all_pos[keep], all_sc[keep], all_legs[keep], all_scan[keep]
    # Per scan, by decreasing score (stable: pairs before single legs at equal score).
    order = np.lexsort((np.arange(all_sc.size), -all_sc, all_scan))
    all_pos, all_sc, all_legs, all_scan = all_pos[order], all_sc[order], all_legs[order], all_scan[order]
    # Leg indices local to each scan.
    local = np.where(all_legs >= 0, all_legs - bounds[all_scan][:, None], -1)
    cut = np.searchsorted(all_scan, np.arange(n_scans + 1))
    return [People(all_pos[a:b], all_sc[a:b], local[a:b]) for a, b in zip(cut[:-1], cut[1:])]


# ---------------------------------------------------------------------------------------------
# The person model's hypotheses
# ---------------------------------------------------------------------------------------------

PERSON_FEATURES = (
    "n_legs", "score_max", "score_min", "leg_distance", "width_max", "width_min", "distance", "occluded",
    "n_near", "n_near_legs", "near_score_max",
)
"""What describes a person hypothesis: its legs (1 or 2), their higher and lower leg score (0 for a lone leg),
their distance (0), the wider and narrower leg cluster's width (0), the person's range, whether a leg is
occluded, and within ``context_radius`` of the person: other clusters, other clusters reaching
``candidate_score``, and their best leg score (0 when none)."""


@dataclass(frozen=True)
class PersonCandidates:
    """Person hypotheses of a batch of scans, in scan order.

    Attributes
    ----------
    scan : ndarray of shape (n,), int
    positions : ndarray of shape (n, 2)
    legs : ndarray of shape (n, 2), int
        Indices of the legs' clusters in the arrays given to :func:`person_candidates`; the second is -1
        for a lone leg.
    features : ndarray of shape (n, len(PERSON_FEATURES))
    """

    scan: np.ndarray
    positions: np.ndarray
    legs: np.ndarray
    features: np.ndarray

    def __len__(self) -> int:
        return int(self.scan.shape[0])


def person_candidates(
    centroids: np.ndarray,
    scores: np.ndarray,
    widths: np.ndarray,
    occluded: np.ndarray,
    scan: np.ndarray,
    n_scans: int,
    config: PairingConfig,
) -> PersonCandidates:
    """The person hypotheses of the clusters of a batch of scans.

    Parameters
    ----------
    centroids : ndarray of shape (n_clusters, 2)
    scores : ndarray of shape (n_clusters,)
        Leg scores in [0, 1].
    widths : ndarray of shape (n_clusters,)
        Chord |P1 Pn| of each cluster (m).
    occluded : ndarray of shape (n_clusters,), bool
        Whether a beam beside the cluster returned from nearer.
    scan : ndarray of shape (n_clusters,), int
        Scan of each cluster, non-decreasing, in ``0 .. n_scans - 1``.
    n_scans : int
    config : PairingConfig

    Returns
    -------
    PersonCandidates
    """
    cent = np.asarray(centroids, dtype=np.float64).reshape(-1, 2)
    sc = np.asarray(scores, dtype=np.float64).reshape(-1)
    wd = np.asarray(widths, dtype=np.float64).reshape(-1)
    occ = np.asarray(occluded, dtype=bool).reshape(-1)
    scan = np.asarray(scan, dtype=np.int64).reshape(-1)
    n = cent.shape[0]
    if not sc.shape[0] == wd.shape[0] == occ.shape[0] == scan.shape[0] == n:
        raise InputError(f"person_candidates: {n} centroids but {sc.shape[0]} scores, {wd.shape[0]} widths, "
                         f"{occ.shape[0]} occlusion flags, {scan.shape[0]} scan indices")
    if n and (np.any(np.diff(scan) < 0) or scan[0] < 0 or scan[-1] >= n_scans):
        raise InputError("person_candidates: scan indices must be non-decreasing and below n_scans")
    cand = np.flatnonzero(sc >= config.candidate_score)
    c_scan = scan[cand]
    c_bounds = np.searchsorted(c_scan, np.arange(n_scans + 1))
    # pairs of leg candidates of one scan closer than max_pair_distance, and lone legs
    pi, pj = _scan_pairs(c_scan, c_bounds)
    pi, pj = cand[pi], cand[pj]
    dist = np.hypot(*(cent[pi] - cent[pj]).T)
    close = dist <= config.max_pair_distance
    pi, pj, dist = pi[close], pj[close], dist[close]
    if config.single_leg == "never":
        si = np.zeros(0, dtype=np.int64)
    elif config.single_leg == "occluded":
        si = cand[occ[cand]]
    else:
        si = cand
    a = np.concatenate([pi, si])
    b = np.concatenate([pj, np.full(si.size, -1, dtype=np.int64)])
    pair = b >= 0
    bb = np.where(pair, b, a)
    pos = 0.5 * (cent[a] + cent[bb])
    sa, sb = sc[a], np.where(pair, sc[bb], 0.0)
    wa, wb = wd[a], np.where(pair, wd[bb], 0.0)
    k_scan = scan[a]
    order = np.argsort(k_scan, kind="stable")
    a, b, bb, pair, pos, sa, sb, wa, wb, k_scan = (v[order] for v in (a, b, bb, pair, pos, sa, sb, wa, wb, k_scan))
    dist = np.concatenate([dist, np.zeros(si.size)])[order]
    # the surroundings: every other cluster of the scan within context_radius of the person
    bounds = np.searchsorted(scan, np.arange(n_scans + 1))
    per = np.diff(bounds)[k_scan]
    hyp = np.repeat(np.arange(a.size), per)
    other = bounds[k_scan][hyp] + (np.arange(hyp.size) - np.repeat(np.cumsum(per) - per, per))
    near = (np.hypot(*(cent[other] - pos[hyp]).T) <= config.context_radius) & (other != a[hyp]) & (other != b[hyp])
    legish = near & (sc[other] >= config.candidate_score)
    n_near = np.bincount(hyp[near], minlength=a.size).astype(np.float64)
    n_legs_near = np.bincount(hyp[legish], minlength=a.size).astype(np.float64)
    best = np.zeros(a.size)
    np.maximum.at(best, hyp[legish], sc[other[legish]])
    feats = np.column_stack([
        np.where(pair, 2.0, 1.0), np.maximum(sa, sb), np.where(pair, np.minimum(sa, sb), 0.0), dist,
        np.maximum(wa, wb), np.where(pair, np.minimum(wa, wb), 0.0), np.hypot(pos[:, 0], pos[:, 1]),
        (occ[a] | (pair & occ[bb])).astype(np.float64), n_near, n_legs_near, best,
    ]) if a.size else np.zeros((0, len(PERSON_FEATURES)))
    return PersonCandidates(k_scan, pos.reshape(-1, 2), np.column_stack([a, b]).astype(np.int64).reshape(-1, 2), feats)


def select_people(
    candidates: PersonCandidates, person_scores: np.ndarray, n_scans: int, config: PairingConfig
) -> tuple[list[np.ndarray], np.ndarray]:
    """The people among scored hypotheses: those reaching ``min_score``, best first, none sharing a leg with or
    closer than ``nms_distance`` to a better one, nor a lone leg closer than ``lone_nms_distance`` to a better lone
    leg (greedy non-maximum suppression, for all scans at once).

    Returns
    -------
    kept : list of ndarray of int, one per scan
        Indices into ``candidates`` of the scan's people, by decreasing score.
    order : ndarray of int
        All kept indices, scan by scan (the concatenation of ``kept``).
    """
    ps = np.asarray(person_scores, dtype=np.float64).reshape(-1)
    if ps.shape[0] != len(candidates):
        raise InputError(f"select_people: {len(candidates)} candidates but {ps.shape[0]} scores")
    alive = np.flatnonzero(ps >= config.min_score)
    k_scan = candidates.scan[alive]
    bounds = np.searchsorted(k_scan, np.arange(n_scans + 1))
    ii, jj = _scan_pairs(k_scan, bounds)
    gi, gj = alive[ii], alive[jj]
    lg = candidates.legs
    share = ((lg[gi, 0] == lg[gj, 0]) | (lg[gi, 0] == lg[gj, 1]) | ((lg[gi, 1] >= 0) & (lg[gi, 1] == lg[gj, 0]))
             | ((lg[gi, 1] >= 0) & (lg[gi, 1] == lg[gj, 1])))
    gap = np.hypot(*(candidates.positions[gi] - candidates.positions[gj]).T)
    close = gap < config.nms_distance
    if config.lone_nms_distance > config.nms_distance:
        close |= (lg[gi, 1] < 0) & (lg[gj, 1] < 0) & (gap < config.lone_nms_distance)
    conflict = share | close
    ii, jj = ii[conflict], jj[conflict]
    # rank: higher score first, ties by index; a candidate is accepted when it outranks every live rival
    rank = np.empty(alive.size, dtype=np.int64)
    rank[np.lexsort((np.arange(alive.size), -ps[alive]))] = np.arange(alive.size)
    state = np.zeros(alive.size, dtype=np.int8)  # 0 open, 1 kept, 2 suppressed
    while True:
        open_ = state == 0
        if not open_.any():
            break
        live = open_[ii] & open_[jj]
        li, lj = ii[live], jj[live]
        beaten = np.zeros(alive.size, dtype=bool)
        beaten[np.where(rank[li] < rank[lj], lj, li)] = True
        accept = open_ & ~beaten
        state[accept] = 1
        hit = np.zeros(alive.size, dtype=bool)
        hit[lj[accept[li]]] = True
        hit[li[accept[lj]]] = True
        state[hit & (state == 0)] = 2
    kept = np.flatnonzero(state == 1)
    kept = kept[np.lexsort((rank[kept], k_scan[kept]))]
    cut = np.searchsorted(k_scan[kept], np.arange(n_scans + 1))
    idx = alive[kept]
    return [idx[x:y] for x, y in zip(cut[:-1], cut[1:])], idx


def people_from_hypotheses(
    candidates: PersonCandidates,
    person_scores: np.ndarray,
    leg_scores: np.ndarray,
    scan: np.ndarray,
    n_scans: int,
    config: PairingConfig,
    leg_threshold: float,
) -> tuple[list[People], np.ndarray, np.ndarray]:
    """The people of every scan from scored hypotheses (:func:`select_people`), with the legs they cite.

    The legs of a scan are its clusters whose leg score reaches ``leg_threshold`` and those of its people,
    in cluster order; ``People.legs`` indexes them.

    Parameters
    ----------
    candidates : PersonCandidates
    person_scores : ndarray of shape (len(candidates),)
    leg_scores : ndarray of shape (n_clusters,)
    scan : ndarray of shape (n_clusters,), int
        Scan of each cluster, non-decreasing.
    n_scans : int
    config : PairingConfig
    leg_threshold : float

    Returns
    -------
    people : list of People, one per scan
    leg_idx : ndarray of int
        Clusters listed as legs, scan by scan.
    leg_bounds : ndarray of shape (n_scans + 1,), int
        Scan ``s`` lists ``leg_idx[leg_bounds[s]:leg_bounds[s + 1]]``.
    """
    kept, idx = select_people(candidates, person_scores, n_scans, config)
    is_leg = np.asarray(leg_scores) >= leg_threshold
    used = candidates.legs[idx]
    is_leg[used[:, 0]] = True
    is_leg[used[:, 1][used[:, 1] >= 0]] = True
    leg_idx = np.flatnonzero(is_leg)
    leg_bounds = np.searchsorted(np.asarray(scan)[leg_idx], np.arange(n_scans + 1))
    local = np.full(np.asarray(leg_scores).shape[0], -1, dtype=np.int64)
    local[leg_idx] = np.arange(leg_idx.size) - leg_bounds[np.asarray(scan)[leg_idx]]
    out = []
    for k in kept:
        lg = candidates.legs[k]
        legs = np.column_stack([local[lg[:, 0]], np.where(lg[:, 1] >= 0, local[np.maximum(lg[:, 1], 0)], -1)])
        out.append(People(candidates.positions[k], np.asarray(person_scores)[k], legs.astype(np.int64).reshape(-1, 2)))
    return out, leg_idx, leg_bounds
