"""Each feature on shapes with a known answer."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.laser.features import FEATURE_SETS, FeatureConfig, compute_features, feature_names
from lsn.laser.segmentation import SegmentationConfig, segment_arrays, segment_scan
from lsn.scan import LaserScan
from lsn.sim.analytic_laser import Scene2D, cast


def _features_of_points(pts: np.ndarray, set_name: str = "all") -> dict[str, float]:
    """Features of one cluster made of exactly ``pts`` (ordered), seen from the origin."""
    r = np.hypot(pts[:, 0], pts[:, 1])
    a = np.arctan2(pts[:, 1], pts[:, 0])
    seg = segment_arrays(r[None, :], np.ones((1, len(r)), bool), a[None, :], 0.001,
                         SegmentationConfig(mode="fixed", jump_distance=10.0, max_width=100.0, min_points=1))
    assert seg.n_clusters == 1
    cfg = FeatureConfig(set=set_name)
    return dict(zip(cfg.names, compute_features(seg, cfg)[0]))


def test_circle_arc_gives_its_radius_and_curvature():
    for radius in (0.05, 0.1, 0.3):
        t = np.linspace(np.pi * 0.6, np.pi * 1.4, 25)  # the arc facing the sensor
        pts = np.column_stack([3.0 + radius * np.cos(t), radius * np.sin(t)])
        f = _features_of_points(pts)
        assert f["radius"] == pytest.approx(radius, rel=1e-6)
        assert f["circularity"] == pytest.approx(0.0, abs=1e-12)
        assert f["mean_curvature"] == pytest.approx(1.0 / radius, rel=1e-6)
        step = t[1] - t[0]
        assert f["mean_angular_diff"] == pytest.approx(step, rel=1e-6)
        assert f["boundary_length"] == pytest.approx(24 * 2 * radius * np.sin(step / 2), rel=1e-9)
        assert f["boundary_regularity"] == pytest.approx(0.0, abs=1e-9)
        chord = 2 * radius * np.sin(0.4 * np.pi)
        assert f["width"] == pytest.approx(chord, rel=1e-9)
        assert f["depth"] == pytest.approx(radius * (1 - np.cos(0.4 * np.pi)), rel=1e-6)
        # the arc bulges towards the sensor: the contour is positive in the middle, 0 at the ends
        assert f["contour_0"] == pytest.approx(0.0, abs=1e-12) and f["contour_7"] == pytest.approx(0.0, abs=1e-12)
        assert f["contour_3"] > 0 and f["contour_4"] > 0


def test_line_gives_zero_linearity_and_width_equal_to_length():
    pts = np.column_stack([np.full(20, 2.0), np.linspace(-0.3, 0.3, 20)])
    f = _features_of_points(pts)
    assert f["linearity"] == pytest.approx(0.0, abs=1e-12)
    assert f["width"] == pytest.approx(0.6, rel=1e-12)
    assert f["boundary_length"] == pytest.approx(0.6, rel=1e-12)
    assert f["depth"] == pytest.approx(0.0, abs=1e-12)
    assert f["mean_curvature"] == pytest.approx(0.0, abs=1e-9)
    assert f["radius"] >= 1e3  # a line is a circle at infinity
    assert f["n_points"] == 20
    assert f["distance"] == pytest.approx(2.0)
    # std about the centroid: sqrt(sum d^2 / (n-1)) of evenly spaced points
    y = np.linspace(-0.3, 0.3, 20)
    assert f["std"] == pytest.approx(np.sqrt(np.sum(y * y) / 19), rel=1e-12)
    assert f["mean_median_dev"] == pytest.approx(np.mean(np.abs(y - np.median(y))), rel=1e-12)
    # a noisy line: linearity is the sum of squared residuals
    rng = np.random.default_rng(0)
    off = rng.normal(0, 0.01, 20)
    f2 = _features_of_points(pts + np.column_stack([off, np.zeros(20)]))
    assert f2["linearity"] == pytest.approx(np.sum((off - off.mean()) ** 2), rel=0.05)


def test_jumps_and_occlusion_flags_from_neighbours():
    # a leg in front of a wall: the wall pieces beside it are occluded on the side facing the leg
    scan, _ = cast(Scene2D(circles=[[2.0, 0.0, 0.06]], segments=[[4.0, -1.0, 4.0, 1.0]]))
    seg = segment_scan(scan, SegmentationConfig(max_width=5.0))
    cfg = FeatureConfig(set="leg_tracker")
    X = dict(zip(cfg.names, compute_features(seg, cfg).T))
    cent = seg.centroids()
    order = np.argsort(cent[:, 1])  # right wall, leg, left wall (by y)
    right, leg, left = order
    assert cent[leg, 0] < 2.0
    assert X["occluded_left"][right] == 1 and X["occluded_right"][right] == 0
    assert X["occluded_right"][left] == 1 and X["occluded_left"][left] == 0
    assert X["occluded_left"][leg] == 0 and X["occluded_right"][leg] == 0
    # jump from the leg to the wall is about 2 m on both sides; the outer wall ends have no neighbour
    assert 1.9 < X["jump_prev"][leg] < 2.1 and 1.9 < X["jump_next"][leg] < 2.1
    assert X["jump_prev"][right] == cfg.no_neighbour_jump
    assert X["jump_next"][left] == cfg.no_neighbour_jump


def test_layouts_are_recorded_and_vectorised_equals_one_by_one():
    assert feature_names("paper", 6) == tuple(f"contour_{i}" for i in range(6)) + ("width", "depth")
    assert len(feature_names("arras")) == 13
    assert feature_names("leg_tracker")[-3:] == ("distance", "occluded_left", "occluded_right")
    with pytest.raises(InputError, match="unknown feature set"):
        FeatureConfig(set="nope")
    rng = np.random.default_rng(1)
    scene = Scene2D(circles=[[1.5, 0.3, 0.05], [2.5, -0.4, 0.07], [3.0, 1.0, 0.2]], segments=[[5, -4, 5, 4], [1, -2, 3, -2]])
    scans = [cast(scene, noise=0.01, rng=rng)[0] for _ in range(3)]
    from lsn.laser.segmentation import segment_scans

    for name in FEATURE_SETS:
        cfg = FeatureConfig(set=name)
        batch = compute_features(segment_scans(scans, SegmentationConfig()), cfg)
        ones = np.vstack([compute_features(segment_scan(s, SegmentationConfig()), cfg) for s in scans])
        np.testing.assert_allclose(batch, ones, rtol=1e-9, atol=1e-12)
        assert np.all(np.isfinite(batch)) and batch.shape[1] == len(cfg.names)


def test_empty_and_tiny_clusters():
    cfg = FeatureConfig(set="all")
    seg = segment_scan(LaserScan(np.full(10, np.inf), 0.0, 0.01), SegmentationConfig())
    assert compute_features(seg, cfg).shape == (0, len(cfg.names))
    # a one-point cluster and two identical points stay finite
    f = _features_of_points(np.array([[1.0, 0.0]]))
    assert np.all(np.isfinite(list(f.values())))
    f = _features_of_points(np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0]]))
    assert np.all(np.isfinite(list(f.values()))) and f["width"] == 0.0
