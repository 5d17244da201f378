"""Realism statistics (lsn.sim.realism) on known geometry, and the sim_realism experiment on real data."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.scan import LaserScan
from lsn.sim import realism as R
from lsn.sim.laser import LEG_TRACKER_SCANNER
from lsn.studies import experiment


def test_euclidean_clusters_link_below_radius_and_drop_small_ones():
    line = np.column_stack([np.arange(5) * 0.1, np.zeros(5)])  # gaps 0.10 < 0.13: one cluster
    pair = np.array([[5.0, 0.0], [5.05, 0.0]])  # too few points
    split = np.array([[10.0, 0.0], [10.1, 0.0], [10.2, 0.0], [10.33, 0.0], [10.43, 0.0], [10.53, 0.0]])  # 0.13 gap
    labels = R.euclidean_clusters(np.concatenate([line, pair, split]), 0.13, 3)
    assert labels.tolist() == [0] * 5 + [-1, -1] + [1, 1, 1, 2, 2, 2]
    with pytest.raises(InputError):
        R.euclidean_clusters(np.zeros((3, 3)))


def test_cluster_shapes_of_a_half_circle():
    # the near half of a leg of radius 6 cm at 2 m, seen from the origin, in beam order
    a = np.linspace(math.pi / 2, 3 * math.pi / 2, 41)
    pts = np.column_stack([2.0 + 0.06 * np.cos(a), 0.06 * np.sin(a)])[::-1]
    sh = R.cluster_shapes([pts])
    assert sh.n_points[0] == 41
    assert sh.width[0] == pytest.approx(0.12, abs=1e-9)
    assert sh.depth[0] == pytest.approx(0.06, abs=1e-9)
    assert sh.range[0] == pytest.approx(2.0 - 0.06 * 2 / math.pi, abs=1e-3)  # centroid of a half-circle arc


def _scan_with_leg(centre: float = 2.0, radius: float = 0.06) -> LaserScan:
    inc = math.radians(0.352)
    angles = -0.6 + inc * np.arange(int(1.2 / inc))
    # a circle at (centre, 0): nearest intersection of each beam; no return (0) elsewhere
    b = -2 * centre * np.cos(angles)
    disc = b * b - 4 * (centre**2 - radius**2)
    r = np.where(disc >= 0, (-b - np.sqrt(np.maximum(disc, 0))) / 2, 0.0)
    return LaserScan(r, float(angles[0]), inc, 0.03, 11.0)


def test_leg_clusters_match_the_marked_centroid():
    scan = _scan_with_leg()
    (cluster,) = R.scan_clusters(scan)
    marked = cluster.mean(axis=0)[None, :]
    shapes, md = R.leg_clusters(scan, np.vstack([marked, [[4.0, 1.0]]]))
    assert md[0] < 1e-12 and md[1] > 1.0
    assert len(shapes) == 1
    assert 0.10 < shapes.width[0] <= 0.12  # the beams that graze the edge see almost the full diameter
    assert shapes.n_points[0] == len(cluster)
    arc = R.arc_clusters(scan, max_angle_deg=15, max_range=5)
    assert len(arc) == 1 and arc.n_points[0] == len(cluster)
    assert len(R.arc_clusters(scan, max_range=1.5)) == 0


def test_binned_summary_median_and_quartiles():
    x = np.repeat([0.25, 0.75], 101)
    v = np.concatenate([np.arange(101), 1000 + np.arange(101)]).astype(float)
    b = R.binned_summary(x, v, np.array([0.0, 0.5, 1.0, 1.5]))
    assert b.count.tolist() == [101, 101, 0]
    assert b.median[:2].tolist() == [50.0, 1050.0] and b.q25[0] == 25.0 and b.q75[1] == 1075.0
    assert np.isnan(b.median[2])


def _organized_plane(depth: float, sigma: float, rng: np.random.Generator) -> np.ndarray:
    v, u = np.mgrid[0:96, 0:128].astype(float)
    x = (u - 63.5) / 525.0
    y = (v - 47.5) / 525.0
    z = depth / (1.0 - 0.3 * x)  # the plane z - 0.3 X = depth, tilted about the vertical axis
    z = z + sigma * rng.standard_normal(z.shape)
    return np.stack([x * z, y * z, z], axis=2)


def test_plane_patch_noise_recovers_the_noise_of_a_plane():
    rng = np.random.default_rng(0)
    pts = _organized_plane(2.0, 0.005, rng)
    pts[:8, :8] = np.nan  # an incomplete tile is left out
    z, s = R.plane_patch_noise(pts, 8)
    assert len(z) == 12 * 16 - 1
    assert np.median(z) == pytest.approx(2.0, abs=0.02)
    assert np.median(s) == pytest.approx(0.005, rel=0.08)
    z0, s0 = R.plane_patch_noise(_organized_plane(2.0, 0.0, rng), 8)
    assert np.max(s0) < 1e-9


def test_depth_level_steps_follow_the_disparity_steps():
    bf = 0.075 * 580.0
    levels = bf / (np.arange(100, 500) / 8.0)  # depths of disparities in 1/8 px steps
    z, step = R.depth_level_steps(np.concatenate([levels, levels, [np.nan]]), max_step=1.0)
    assert len(step) == len(levels) - 1
    expect = z**2 / (8 * bf)
    assert np.allclose(step, expect, rtol=0.02)


def test_edge_gaps_finds_the_shadow_left_of_a_foreground_block():
    z = np.full((10, 60), 3.0)
    z[:, 30:45] = 1.0  # foreground block
    z[:, 25:30] = np.nan  # 5 missing pixels left of its left edge
    pts = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=2)
    gaps = R.edge_gaps(pts, axis=1)
    assert gaps.n_edges == 20  # the left and the right edge on each row
    assert gaps.n_bridged == 10 and gaps.bridged_fraction == 0.5
    assert gaps.gap_px.tolist() == [5] * 10 and gaps.near_right.all()
    assert gaps.n_near_right == 10 and gaps.n_bridged_near_right == 10
    assert np.allclose(gaps.z_near, 1.0) and np.allclose(gaps.z_far, 3.0)
    assert R.edge_gaps(pts, axis=0).n_edges == 0
    d, nan_frac = R.nan_fraction_vs_depth(pts, patch=5)  # the two all-missing 5x5 tiles have no depth
    assert len(d) == 2 * 12 - 2 and np.all(nan_frac == 0.0)
    assert np.sort(d).tolist() == [1.0] * 6 + [3.0] * 16
    pts[0, 0, 2] = np.nan
    d, nan_frac = R.nan_fraction_vs_depth(pts, patch=5)
    assert nan_frac.max() == pytest.approx(1 / 25)


def test_border_margins_measure_the_invalid_bands():
    z = np.ones((48, 64))
    z[:, :7] = np.nan
    z[:, -3:] = np.nan
    z[:5] = np.nan
    pts = np.stack([z, z, z], axis=2)
    assert R.border_margins(pts) == {"left": 7, "right": 3, "top": 5, "bottom": 0}


@pytest.mark.slow
def test_quick_experiment_on_the_real_recordings(real_data, tmp_path):
    # loaded as `lsn experiment sim_realism` loads it
    assert experiment.run("sim_realism", ["--quick", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for name in ("legs.csv", "background.csv", "kinect.csv", "kinect_frames.csv", "config.json",
                 "legs_vs_range.png", "legs_height_sweep.png", "background_clusters.png",
                 "kinect_noise_quantisation_density.png", "kinect_edge_gaps.png"):
        assert (tmp_path / name).is_file(), name
    # every marked leg of the bag is a cluster of ours: leg_tracker's clustering is reproduced
    legs = summary["real_legs"]
    assert legs["legs_matched"] >= 0.98 * legs["legs_marked"] and legs["match_distance_median_m"] < 1e-4
    # real legs at 1-2 m are 5-25 cm wide (positive_4.bag: 0.148 m)
    widths = summary["leg_width_median_1_2m"]
    assert 0.05 < widths["real"] < 0.25
    # the simulator's leg_tracker scanner at its mount height sees simulated legs as wide as the real ones
    # (within 1 cm: 0.149 vs 0.148 m; trouser legs that followed the calf and ankle gave 0.132 m here)
    assert abs(widths[f"leg_tracker@{LEG_TRACKER_SCANNER.mount_height:.2f}"] - widths["real"]) < 0.01
    # simulated Kinect plane-fit noise near 1 m within a factor of 2 of the real (the literature model: 2.2x)
    noise_k = summary["kinect_plane_residual_median_m"]
    for depth in ("0.875", "1.125"):
        assert 0.5 < noise_k["sim"][depth] / noise_k["real"][depth] < 2.0, depth
    # background: the cluttered simulated rooms give small clusters as the real negative bag does
    # (median width 0.24 m real; furnished rooms without clutter: 0.46-0.51 m)
    real_bg, sim_bg = summary["background"]
    assert real_bg["source"] == "real" and sim_bg["source"] == "sim"
    assert abs(sim_bg["width_p50"] - real_bg["width_p50"]) < 0.1
    assert 0.5 < sim_bg["clusters_per_scan"] / real_bg["clusters_per_scan"] < 2.0
    # real Kinect depth noise grows with range (desk frame: 0.6-1.7 m)
    noise = summary["kinect_plane_residual_median_m"]["real"]
    depths = sorted(noise, key=float)
    assert float(depths[-1]) - float(depths[0]) > 0.5
    assert noise[depths[-1]] > 1.5 * noise[depths[0]]
    # the real scanner's static-beam noise is a few millimetres
    med = [m for m in summary["real_laser_noise"]["median_std_m"] if m is not None]
    assert 0.001 < np.median(med) < 0.008
