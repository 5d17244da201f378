"""People from legs: pair leg detections of one scan into people.

Two legs closer than ``max_pair_distance`` form a person at their midpoint with the
mean of their scores. Legs are paired closest first, each leg at most once. A leg
left alone becomes a person of its own (the other leg hidden behind it, merged into
it, or occluded by something else) according to ``single_leg``: ``"never"``,
``"occluded"`` (only when the beam beside the cluster returned from nearer, i.e.
something stands in front of it) or ``"always"``; its score is multiplied by
``single_leg_factor``.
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
    single_leg_factor: float = field(0.5, description="score multiplier of a one-leg person")
    min_score: float = field(0.0, description="people scoring lower are dropped")

    def __post_init__(self) -> None:
        if not self.max_pair_distance > 0:
            raise InputError(f"PairingConfig.max_pair_distance must be > 0, got {self.max_pair_distance}")
        if self.single_leg not in ("never", "occluded", "always"):
            raise InputError(f"PairingConfig.single_leg must be 'never', 'occluded' or 'always', got {self.single_leg!r}")
        if not 0.0 <= self.single_leg_factor <= 1.0:
            raise InputError(f"PairingConfig.single_leg_factor must lie in [0, 1], got {self.single_leg_factor}")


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
    per = np.diff(bounds)
    size = per[scan]  # legs in each leg's scan
    first = bounds[scan]
    n_after = first + size - 1 - np.arange(n)  # legs after i in its scan
    ii = np.repeat(np.arange(n), n_after)
    jj = ii + 1 + (np.arange(ii.size) - np.repeat(np.cumsum(n_after) - n_after, n_after))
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
