"""lsn.studies.laser_training: folds of recordings (or of blocks of scans when recordings are few), scanner names."""

from __future__ import annotations

import numpy as np

from lsn.laser.data import ClusterSet
from lsn.studies.laser_training import recording_folds, scanners_of


def _set(sources: list[str], scans: list[int], legs: list[bool]) -> ClusterSet:
    group = np.concatenate([np.full(n * 4, g) for g, n in enumerate(scans)])
    scan = np.concatenate([np.repeat(np.arange(n), 4) for n in scans])
    y = np.concatenate([(np.arange(n * 4) % 4 == 0).astype(int) if leg else np.zeros(n * 4, int)
                        for n, leg in zip(scans, legs)])
    return ClusterSet(np.zeros((y.size, 1)), y, group, scan, np.zeros((y.size, 2)), sources, ("f",))


def test_many_recordings_fold_whole_with_their_decimated_copies():
    names = [f"positive_{i}.bag" for i in range(6)] + [f"sick_tim:sim_{i}" for i in range(4)]
    names += ["positive_0.bag@x2", "positive_3.bag@x3"]
    cs = _set(names, [30] * len(names), [True] * len(names))
    fold = recording_folds(cs, 3, seed=0)
    for g in range(len(names)):
        assert np.unique(fold[cs.group == g]).size == 1  # a recording is never split
    assert fold[cs.group == 0][0] == fold[cs.group == 10][0] and fold[cs.group == 3][0] == fold[cs.group == 11][0]
    assert set(fold) == {0, 1, 2}


def test_a_single_bag_is_folded_by_blocks_so_every_fold_has_legs():
    cs = _set(["positive_2.bag", "negative.bag:/a", "negative.bag:/b"], [83, 435, 434], [True, False, False])
    fold = recording_folds(cs, 3, seed=0)
    for f in range(3):
        assert cs.y[fold == f].any() and (cs.y[fold == f] == 0).any() and cs.y[fold != f].any()
    # blocks of 20 consecutive scans stay together
    blk = cs.group * 1_000_000 + cs.scan // 20
    assert all(np.unique(fold[blk == b]).size == 1 for b in np.unique(blk))


def test_scanners_of_names_real_decimations_and_simulated_presets():
    cs = _set(["positive_1.bag", "positive_1.bag@x3", "negative_2.bag:/left_scan", "rplidar_a:empty_sim_office_0"],
              [2, 2, 2, 2], [True, True, False, False])
    assert scanners_of(cs) == ["leg_tracker (real)", "leg_tracker (real, beams x3)", "rplidar_a (simulated)"]
