"""Segmentation of synthetic scans with known clusters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.laser.segmentation import SegmentationConfig, segment_scan, segment_scans
from lsn.scan import LaserScan
from lsn.sim.analytic_laser import Scene2D, cast

LEGS = Scene2D(circles=[[2.0, 0.1, 0.06], [2.0, -0.1, 0.06]], segments=[[4.0, -1.0, 4.0, 1.0]])


def test_two_legs_20cm_apart_at_2m_stay_two():
    scan, hit = cast(LEGS)
    seg = segment_scan(scan, SegmentationConfig(max_width=5.0))
    cent = seg.centroids()
    legs = np.flatnonzero(np.hypot(cent[:, 0] - 2.0, cent[:, 1]) < 0.3)
    assert len(legs) == 2
    assert sorted(np.round(cent[legs, 1], 1)) == [-0.1, 0.1]
    # every point of a leg cluster is a beam that hit that leg
    for k in legs:
        beams = seg.beam[seg.start[k] : seg.start[k] + seg.count[k]]
        assert len(np.unique(hit[beams])) == 1 and hit[beams][0] in (0, 1)
    # the wall is cut into three pieces by the legs' shadows
    assert seg.n_clusters == 5


def test_no_return_beam_splits_a_cluster_and_never_joins():
    scan, hit = cast(Scene2D(circles=[], segments=[[2.0, -0.5, 2.0, 0.5]]))
    seg = segment_scan(scan, SegmentationConfig())
    assert seg.n_clusters == 1
    wall = np.flatnonzero(hit == 0)
    for bad in (np.inf, np.nan, 0.0, -np.inf, 50.0):
        r = scan.ranges.copy()
        r[wall[len(wall) // 2]] = bad
        s2 = segment_scan(LaserScan(r, scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max), SegmentationConfig())
        assert s2.n_clusters == 2, bad
        assert wall[len(wall) // 2] not in s2.beam
        assert s2.count.sum() == len(wall) - 1


def test_min_points_and_max_width():
    scan, _ = cast(LEGS)
    assert segment_scan(scan, SegmentationConfig(max_width=5.0)).n_clusters == 5
    # the wall pieces are wider than 0.5 m: only the legs are left
    seg = segment_scan(scan, SegmentationConfig(max_width=0.5))
    assert seg.n_clusters == 3  # two legs and the short middle wall piece between their shadows
    big = segment_scan(scan, SegmentationConfig(max_width=5.0, min_points=20))
    assert np.all(big.count >= 20) and big.n_clusters == 2  # the two long wall pieces (26 points each)


def test_adaptive_threshold_grows_with_range():
    # Two posts 0.2 m apart side by side: at 2 m they are two clusters with either threshold;
    # a wall seen at grazing incidence far away has point gaps above 0.13 m: fixed splits it, adaptive keeps it.
    inc = math.radians(1.0)
    wall = Scene2D(circles=[], segments=[[6.0, 0.0, 9.0, 1.5]])
    scan, hit = cast(wall, n_beams=60, angle_min=0.0, angle_increment=inc, range_max=20.0)
    pts = scan.points()
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    assert gaps.max() > 0.13 and gaps.max() < 0.5
    fixed = segment_scan(scan, SegmentationConfig(mode="fixed", jump_distance=0.13, max_width=10.0, min_points=1))
    adaptive = segment_scan(scan, SegmentationConfig(mode="adaptive", adaptive_lambda_deg=10.0, max_width=10.0, min_points=1))
    assert fixed.n_clusters > 1
    assert adaptive.n_clusters == 1
    # a 5 cm range step: the fixed 0.13 m threshold never splits it; the adaptive one splits it at 0.5 m, not at 5 m
    inc = 0.006135923322290182
    ad_cfg = SegmentationConfig(mode="adaptive", adaptive_lambda_deg=10.0, adaptive_noise=0.01)
    for r0, n_adaptive in ((0.5, 2), (5.0, 1)):
        ranges = np.r_[np.full(10, r0), np.full(10, r0 + 0.05)]
        step = LaserScan(ranges, 0.0, inc)
        assert segment_scan(step, ad_cfg).n_clusters == n_adaptive
        assert segment_scan(step, SegmentationConfig(mode="fixed", jump_distance=0.13)).n_clusters == 1


def test_batch_equals_one_by_one_and_never_crosses_scans():
    rng = np.random.default_rng(3)
    scans = [cast(LEGS, noise=0.005, rng=rng, stamp=i)[0] for i in range(4)]
    batch = segment_scans(scans, SegmentationConfig())
    # each scan: two legs and the wall cut in three by their shadows
    assert batch.n_clusters == 4 * 5 and np.bincount(batch.scan).tolist() == [5, 5, 5, 5]
    for i, s in enumerate(scans):
        one = segment_scan(s, SegmentationConfig())
        assert one.n_clusters == 5
        np.testing.assert_allclose(batch.centroids()[batch.scan == i], one.centroids())
    # a wall touching both ends of the scan must not join across scans
    assert np.all(batch.scan[:-1] <= batch.scan[1:])


def test_bad_input_gives_empty_result_or_clear_error():
    empty = LaserScan(np.zeros(0), 0.0, 0.01)
    assert segment_scan(empty, SegmentationConfig()).n_clusters == 0
    dark = LaserScan(np.full(100, np.inf), 0.0, 0.01)
    assert segment_scan(dark, SegmentationConfig()).n_clusters == 0
    nan = LaserScan(np.full(100, np.nan), 0.0, 0.01)
    assert segment_scan(nan, SegmentationConfig()).n_clusters == 0
    assert segment_scans([], SegmentationConfig()).n_clusters == 0
    with pytest.raises(InputError, match="same number of beams"):
        segment_scans([LaserScan(np.ones(5), 0, 0.1), LaserScan(np.ones(6), 0, 0.1)], SegmentationConfig())
    with pytest.raises(InputError, match="jump_distance"):
        SegmentationConfig(jump_distance=-1.0)
    with pytest.raises(InputError, match="mode"):
        SegmentationConfig(mode="other")  # type: ignore[arg-type]
