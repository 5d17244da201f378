"""CLEAR-MOT and HOTA on hand-made sequences with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.eval.mot import MotFrame, clear_mot, hota

T = [(1, (0.0, 0.0)), (2, (5.0, 0.0))]


def _frame(tracks: list[tuple[int, tuple[float, float]]]) -> MotFrame:
    return MotFrame.of([i for i, _ in T], [p for _, p in T], [i for i, _ in tracks], [p for _, p in tracks])


def test_clear_mot_of_a_known_case():
    frames = [
        _frame([(10, (0.1, 0.0)), (20, (5.1, 0.0))]),  # both matched
        _frame([(10, (0.1, 0.0)), (20, (5.1, 0.0)), (30, (10.0, 10.0))]),  # one false positive
        _frame([(10, (0.1, 0.0))]),  # truth 2 missed
        _frame([(10, (0.0, 0.0)), (40, (5.0, 0.0))]),  # truth 2 now follows track 40: an identity switch
        _frame([(10, (0.0, 0.0)), (40, (5.8, 0.0))]),  # 0.8 m away: beyond 0.75 m, a miss and a false positive
    ]
    r = clear_mot(frames, max_distance=0.75)
    # motmetrics counts the switch apart from the matches: 7 matches + 1 switch = 8 truths found
    assert (r["truths"], r["matches"], r["misses"], r["false_positives"], r["id_switches"]) == (10, 7, 2, 2, 1)
    assert r["mota"] == pytest.approx(1 - (2 + 2 + 1) / 10)
    assert r["motp"] == pytest.approx(0.5 / 8)  # five matches 0.1 m off, three exact
    assert r["precision"] == pytest.approx(8 / 10) and r["recall"] == pytest.approx(8 / 10)
    assert r["frames"] == 5 and r["truth_ids"] == 2


def test_perfect_tracks_and_empty_tracks():
    perfect = [_frame([(7, (0.0, 0.0)), (8, (5.0, 0.0))]) for _ in range(4)]
    r = clear_mot(perfect)
    assert r["mota"] == 1.0 and r["motp"] == 0.0 and r["id_switches"] == 0 and r["idf1"] == 1.0
    h = hota(perfect)
    assert h["hota"] == pytest.approx(1.0) and h["assa"] == pytest.approx(1.0) and h["deta"] == pytest.approx(1.0)
    none = [_frame([]) for _ in range(4)]
    assert clear_mot(none)["mota"] == 0.0 and clear_mot(none)["misses"] == 8
    assert hota(none)["hota"] == 0.0


def test_hota_halves_association_when_a_track_swaps_halfway():
    # truth 1 is followed by track 7 for two frames, then by track 8: DetA 1, AssA 0.5
    frames = [MotFrame.of([1], [(0.0, 0.0)], [7 if k < 2 else 8], [(0.0, 0.0)]) for k in range(4)]
    h = hota(frames)
    assert h["deta"] == pytest.approx(1.0)
    assert h["assa"] == pytest.approx(0.5)
    assert h["hota"] == pytest.approx(np.sqrt(0.5))


def test_bad_frames_are_refused():
    with pytest.raises(InputError, match="an id appears twice"):
        MotFrame.of([1, 1], [(0, 0), (1, 1)], [], [])
    with pytest.raises(InputError, match="2 truth ids for 1 positions"):
        MotFrame.of([1, 2], [(0, 0)], [], [])
