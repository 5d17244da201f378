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
