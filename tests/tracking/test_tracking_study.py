"""The simulated tracking study's rules: walkers who give way, and what counts as a track on a static object."""

from __future__ import annotations

import numpy as np

from lsn.studies.tracking import SequenceTruth, TrackingStudyConfig, _world, evaluate, truth_ids
from lsn.tracking.tracker import Track


def _track(tid: int, xy) -> Track:
    p = np.asarray(xy, dtype=np.float64)
    return Track(tid, p, p, np.zeros(2), 1.0, 1.0, 5, 0)


def test_a_person_walking_past_a_static_object_is_not_a_track_on_it() -> None:
    # a coat stand at (2, 0); a person walks past it 0.3 m away for 10 frames with track 1 on them; track 2 sits on
    # the stand itself: only track 2 is a track on a static object
    n = 10
    person = np.column_stack([np.linspace(1.8, 2.2, n), np.full(n, 0.3)])
    seq = SequenceTruth("t", "rgbd", list(np.arange(n) / 10.0), [None] * n,
                        [np.array([0]) for _ in range(n)], [person[k:k + 1] for k in range(n)],
                        [np.zeros((0, 2)) for _ in range(n)], np.array([[2.0, 0.0]]))
    run = {"detections": [np.zeros((0, 2))] * n, "track_seconds": 0.0,
           "tracks": [[_track(1, person[k]), _track(2, [2.02, -0.01])] for k in range(n)]}
    r = evaluate(seq, run)
    assert r["tracks_on_static_objects"] == 1
    assert r["false_positives"] == n and r["misses"] == 0
    # the person's track alone: none on the static object
    run["tracks"] = [[_track(1, person[k])] for k in range(n)]
    assert evaluate(seq, run)["tracks_on_static_objects"] == 0


def test_a_track_on_a_hidden_person_does_not_stand_in_for_a_counted_one() -> None:
    # counted person 7 at (2.3, 3.0); a person not counted (under 30 % in sight) at (2.4, 2.3), 0.7 m from them,
    # with track 2 on them all along; person 7's own track 5 starts at frame 4 (the validation sequence
    # rgbd_walking_8 of seed 101, frames 21-24). Matching the counted people first gave track 2 to person 7 for
    # frames 0-3 and then counted track 5 as an identity switch; matched with the hidden person too, track 2 is
    # on the hidden person: person 7 is missed for 4 frames and found by one track, without a switch.
    n = 8
    seq = SequenceTruth("t", "rgbd", list(np.arange(n) / 10.0), [None] * n,
                        [np.array([7]) for _ in range(n)], [np.array([[2.3, 3.0]]) for _ in range(n)],
                        [np.array([[2.4, 2.3]]) for _ in range(n)], np.zeros((0, 2)))
    run = {"detections": [np.zeros((0, 2))] * n, "track_seconds": 0.0,
           "tracks": [[_track(2, [2.17, 2.28])] + ([_track(5, [2.14, 2.98])] if k >= 4 else []) for k in range(n)]}
    r = evaluate(seq, run)
    assert (r["id_switches"], r["misses"], r["false_positives"]) == (0, 4, 0)
    assert r["recall_tracks"] == 0.5


def test_walkers_in_the_study_give_way() -> None:
    # crossing people: with the study's default they never come closer than 0.45 m (companions side by side walk
    # 0.5-0.6 m apart); without giving way some walk through each other
    def closest(cfg: TrackingStudyConfig, seed: int) -> float:
        world, *_ = _world("crossing", 8, 12.0, cfg, np.random.default_rng(seed))
        best = np.inf
        for t in np.arange(0.0, 12.0, 0.1):
            xy = np.array([p.position[:2] for p in world(float(t)).people]).reshape(-1, 2)
            if len(xy) > 1:
                d = np.linalg.norm(xy[:, None] - xy[None], axis=2)
                best = min(best, float(d[np.triu_indices(len(xy), 1)].min()))
        return best

    cfg = TrackingStudyConfig()
    assert cfg.walker_clearance == 0.6
    assert min(closest(cfg, s) for s in (0, 1)) >= 0.45
    assert min(closest(TrackingStudyConfig(walker_clearance=None), s) for s in (0, 1)) < 0.45


def test_labelled_people_keep_their_ids_from_scan_to_scan() -> None:
    # two walkers 1.5 m apart stepping 0.1 m a scan, a third who appears at scan 3; scan 5 sees nobody
    people = [np.array([[1.0 + 0.1 * k, 0.0], [1.0 + 0.1 * k, 1.5]]) for k in range(3)]
    people += [np.array([[1.3, 1.5], [3.0, -2.0], [1.3, 0.0]]), np.array([[1.4, 0.0], [3.1, -2.0]]),
               np.zeros((0, 2)), np.array([[1.5, 0.0]])]
    ids = truth_ids(people)
    assert [i.tolist() for i in ids[:3]] == [[0, 1]] * 3
    assert ids[3].tolist() == [1, 2, 0]  # order of the scan's people, ids carried
    assert ids[4].tolist() == [0, 2]
    assert ids[5].tolist() == []
    assert ids[6].tolist() == [3]  # after a scan without people nobody is carried over
