"""CLEAR-MOT and HOTA on hand-made sequences with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.eval.mot import MotFrame, clear_mot, distractor_matched, hota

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


def test_a_track_is_on_the_person_nearest_to_it_counted_or_hidden() -> None:
    # validation sequence rgbd_walking_8 (seed 201), frame 39: counted people at (2.08, 2.54) and (2.45, 2.02), hidden
    # ones at (1.70, 2.05) and (3.03, 1.82); tracks 3 and 2 on the counted two (0.12 m), track 4 on the hidden one at
    # (3.03, 1.82), track 1 between that one (0.30 m) and a counted one (0.37 m): 1 and 4 are on hidden people
    truth = np.array([[2.08, 2.54], [2.45, 2.02]])
    hidden = np.array([[1.70, 2.05], [3.03, 1.82]])
    tracks = np.array([[2.73, 1.77], [2.35, 2.08], [1.96, 2.53], [3.14, 1.93]])  # ids 1, 2, 3, 4
    assert distractor_matched(tracks, truth, hidden, 0.75).tolist() == [True, False, False, True]
    # rgbd_walking_4 (seed 301), frame 64: two tracks on one counted person (0.11 and 0.25 m), a hidden person 0.52
    # and 0.71 m from them. Both stay in the scoring (one match, one false positive); one assignment over counted and
    # hidden people together gave the nearer track to the hidden person, so the counted person switched tracks
    truth = np.array([[1.81, 2.51]])
    hidden = np.array([[1.26, 2.23], [1.27, 1.60]])
    assert distractor_matched(np.array([[1.74, 2.43], [1.75, 2.75]]), truth, hidden).tolist() == [False, False]
    # no distractor: nothing is taken; a track on nobody, or farther than 0.75 m from every hidden person, is scored
    assert not distractor_matched(tracks, truth, np.zeros((0, 2))).any()
    assert distractor_matched(np.array([[9.0, 9.0], [0.4, 1.6]]), truth, hidden).tolist() == [False, False]
    assert distractor_matched(np.array([[1.3, 2.2]]), np.zeros((0, 2)), hidden).tolist() == [True]
    assert distractor_matched(np.zeros((0, 2)), truth, hidden).shape == (0,)


def test_a_match_of_long_ago_does_not_take_the_track_from_who_had_it_the_frame_before():
    # person 1 is followed by track 3, then missed while track 3 goes on to person 2 (0.8 m from person 1); person 1
    # is then found by track 4. In the third frame track 3 is within 0.75 m of person 1 again (0.4 m), but it followed
    # person 2 in the frame before: the matches are 2-3 and 1-4 (one switch, person 1's: 3 -> 4), and stay so in the
    # fourth. py-motmetrics 1.4 gave track 3 back to person 1 (its last match, of two frames before), so person 2
    # switched to track 4 in the third frame and both switched back in the fourth: 3 switches.
    def f(truths, tracks):
        return MotFrame.of([i for i, _ in truths], [p for _, p in truths], [i for i, _ in tracks], [p for _, p in tracks])

    frames = [
        f([(1, (0.0, 0.0))], [(3, (0.0, 0.0))]),
        f([(1, (0.0, 0.0)), (2, (0.8, 0.0))], [(3, (0.8, 0.0))]),
        f([(1, (0.1, 0.0)), (2, (0.6, 0.0))], [(3, (0.5, 0.0)), (4, (0.1, 0.0))]),
        f([(1, (0.1, 0.0)), (2, (1.0, 0.0))], [(3, (0.95, 0.0)), (4, (0.1, 0.0))]),
    ]
    r = clear_mot(frames)
    assert (r["id_switches"], r["misses"], r["false_positives"], r["matches"]) == (1, 1, 0, 5)
    assert r["motp"] == pytest.approx((0.0 + 0.0 + 0.1 + 0.0 + 0.05 + 0.0) / 6)
    # person 1 found, lost, found again (3 of 4 frames: not mostly tracked); person 2 in all 3 of theirs
    assert r["fragmentations"] == 1 and r["mostly_tracked"] == 1 and r["mostly_lost"] == 0
