import numpy as np
import pytest

from lsn.errors import InputError
from lsn.eval import DetectionCounts, match_positions, pr_curve, precision_recall_f1


def test_hungarian_prefers_global_optimum_over_greedy():
    # Greedy nearest-first would pair det 0 with truth 0 (0.1 m) and leave det 1 unmatched
    # (truth 1 is 0.6 m away); the optimal assignment matches both within 0.5 m.
    det = [[0.0, 0.0], [0.4, 0.0]]
    tru = [[0.1, 0.0], [-0.35, 0.0]]
    m = match_positions(det, tru, 0.5)
    assert m.n_true_positives == 2
    assert sorted(map(tuple, m.pairs)) == [(0, 1), (1, 0)]
    assert m.n_false_positives == 0 and m.n_false_negatives == 0


def test_pairs_beyond_radius_are_not_matched():
    m = match_positions([[0, 0], [5, 5]], [[0.3, 0.0]], 0.5)
    assert m.pairs.tolist() == [[0, 0]]
    assert m.unmatched_detections.tolist() == [1]
    assert m.unmatched_truths.tolist() == []
    np.testing.assert_allclose(m.distances, [0.3])


def test_floor_matching_ignores_height_unless_asked():
    m2 = match_positions([[0, 0, 1.7]], [[0, 0, 0.0]], 0.5)
    m3 = match_positions([[0, 0, 1.7]], [[0, 0, 0.0]], 0.5, dims=3)
    assert m2.n_true_positives == 1 and m3.n_true_positives == 0


def test_empty_inputs_and_bad_values():
    m = match_positions([], [[1, 1]], 0.5)
    assert m.n_false_negatives == 1 and m.n_true_positives == 0
    with pytest.raises(InputError, match="NaN"):
        match_positions([[np.nan, 0]], [[0, 0]], 0.5)
    with pytest.raises(InputError, match="shape"):
        match_positions([1, 2, 3], [[0, 0]], 0.5)


def test_counts_and_pr_curve():
    c = DetectionCounts()
    c.add(tp=8, fp=2, fn=2)
    c.add(tp=2, fp=0, fn=0)
    assert c.recall == pytest.approx(10 / 12) and c.precision == pytest.approx(10 / 12)
    assert c.fp_per_frame == pytest.approx(1.0)
    p, r, f = precision_recall_f1([1, 1, 0, 0], [1, 0, 1, 0])
    assert (p, r, f) == (0.5, 0.5, 0.5)
    curve = pr_curve(np.array([1, 1, 0, 1, 0]), np.array([0.9, 0.8, 0.7, 0.6, 0.1]))
    # At threshold 0.6: tp=3, fp=1 -> P=0.75, R=1, F1=6/7.
    assert curve["max_f1"] == pytest.approx(6 / 7)
    assert curve["max_f1_threshold"] == pytest.approx(0.6)
