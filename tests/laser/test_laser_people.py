"""Pairing legs into people."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.laser.people import PairingConfig, pair_legs


def test_two_close_legs_make_one_person_at_their_midpoint():
    legs = np.array([[2.0, 0.1], [2.0, -0.1], [4.0, 1.0]])
    people = pair_legs(legs, np.array([0.9, 0.7, 0.8]), PairingConfig(max_pair_distance=0.5, single_leg="never"))
    assert len(people) == 1
    np.testing.assert_allclose(people.positions[0], [2.0, 0.0])
    assert people.scores[0] == pytest.approx(0.8)
    assert sorted(people.legs[0]) == [0, 1]


def test_closest_pairs_first_each_leg_once_and_single_legs():
    # four legs in a row, 0.3 m apart except the middle pair (0.2 m): pairs (1,2), then 0 and 3 alone
    legs = np.array([[1.0, 0.0], [1.0, 0.3], [1.0, 0.5], [1.0, 0.8]])
    sc = np.ones(4)
    p = pair_legs(legs, sc, PairingConfig(max_pair_distance=0.35, single_leg="always", single_leg_factor=0.5))
    assert len(p) == 3
    np.testing.assert_allclose(p.positions[0], [1.0, 0.4])  # the pair scores highest and comes first
    assert sorted(p.scores) == [0.5, 0.5, 1.0]
    only = pair_legs(legs, sc, PairingConfig(max_pair_distance=0.35, single_leg="occluded"),
                     occluded=np.array([True, False, False, False]))
    assert len(only) == 2 and {tuple(x) for x in only.legs} == {(1, 2), (0, -1)}
    assert len(pair_legs(legs, sc, PairingConfig(max_pair_distance=0.35, single_leg="never"))) == 1
    dropped = pair_legs(legs, sc, PairingConfig(max_pair_distance=0.35, single_leg="always", min_score=0.6))
    assert len(dropped) == 1


def test_bad_input():
    assert len(pair_legs(np.zeros((0, 2)), np.zeros(0), PairingConfig())) == 0
    with pytest.raises(InputError, match="finite"):
        pair_legs(np.array([[np.nan, 0.0]]), np.array([1.0]), PairingConfig())
    with pytest.raises(InputError, match="scores"):
        pair_legs(np.zeros((2, 2)), np.zeros(3), PairingConfig())
    with pytest.raises(InputError, match="max_pair_distance"):
        PairingConfig(max_pair_distance=0.0)


def test_batch_pairing_equals_one_scan_at_a_time():
    from lsn.laser.people import pair_legs_batch

    rng = np.random.default_rng(0)
    counts = rng.integers(0, 7, 300)
    scan = np.repeat(np.arange(300), counts)
    pos = rng.uniform(-1.5, 1.5, (scan.size, 2))
    sc = rng.random(scan.size)
    occ = rng.random(scan.size) < 0.5
    for single in ("never", "occluded", "always"):
        cfg = PairingConfig(max_pair_distance=0.7, single_leg=single, min_score=0.1)
        batch = pair_legs_batch(pos, sc, scan, 300, cfg, occ)
        assert len(batch) == 300
        for s in range(300):
            m = scan == s
            one = pair_legs(pos[m], sc[m], cfg, occ[m])
            got = sorted((tuple(np.round(p, 12)), round(float(q), 12), tuple(sorted(lg))) for p, q, lg in
                         zip(batch[s].positions, batch[s].scores, batch[s].legs))
            want = sorted((tuple(np.round(p, 12)), round(float(q), 12), tuple(sorted(lg))) for p, q, lg in
                          zip(one.positions, one.scores, one.legs))
            assert got == want, (single, s)
            assert np.all(np.diff(batch[s].scores) <= 0)
