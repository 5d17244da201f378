"""Merging posed sensors into one voxel cloud: binning, distance compensation, summing, cropping."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.geometry import POSE_TOLERANCE
from lsn.sim.analytic_voxel import look_at
from lsn.voxel import merge
from lsn.voxel.merge import MergeConfig, VoxelCloud, merge_clouds, sum_by_key

CFG = MergeConfig(voxel_size=0.04, volume_min=(0.0, 0.0, 0.0), volume_max=(2.0, 2.0, 2.0), reference_range=1.0)


def _pose(eye, target):
    return look_at(eye, target)


def _points_at(world_pts: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World points expressed in the sensor frame of ``pose``."""
    r, t = pose[:3, :3], pose[:3, 3]
    return (world_pts - t) @ r


def test_one_voxel_seen_by_two_sensors_sums_distance_compensated_counts():
    target = np.array([1.02, 1.02, 1.02])  # centre of voxel (25, 25, 25)
    near = _pose([1.02, 1.02, 3.02], target)  # 2 m above
    far = _pose([4.02, 1.02, 1.02], target)  # 3 m to the side
    pts_near = _points_at(np.repeat(target[None], 5, axis=0), near)  # 5 returns at range 2
    pts_far = _points_at(np.repeat(target[None], 2, axis=0), far)  # 2 returns at range 3
    cloud = merge_clouds([pts_near, pts_far], [near, far], CFG)
    idx, val = cloud.occupied()
    assert idx.tolist() == [[25, 25, 25]]
    # 5 points * (2/1)^2 + 2 points * (3/1)^2 = 20 + 18
    assert val[0] == pytest.approx(38.0, rel=1e-5)
    np.testing.assert_allclose(cloud.centers(idx)[0], target, atol=1e-9)


def test_distance_compensation_makes_a_surface_equally_bright_from_near_and_far():
    # A sensor sampling a wall with a fixed angular step puts (r_far/r_near)^2 fewer points per voxel at r_far.
    cfg = MergeConfig(voxel_size=0.04, volume_min=(-1, -1, 0), volume_max=(1, 1, 6), reference_range=1.0, max_range=7)
    pose = np.eye(4)
    out = []
    for r in (2.0, 4.0):
        a = np.arange(-0.1, 0.1, 0.002)  # a fixed angular step: 2 mm spacing at 1 m, r-fold coarser at r
        u, v = np.meshgrid(a, a)
        pts = np.column_stack([u.ravel() * r, v.ravel() * r, np.full(u.size, r - 0.02)])
        idx, val = merge_clouds([pts], [pose], cfg).occupied()
        out.append(np.median(val))
    assert out[1] == pytest.approx(out[0], rel=0.1)


def test_points_outside_the_volume_and_no_returns_are_dropped():
    pose = np.eye(4)
    pts = np.array([[0.5, 0.5, 1.0], [np.nan, np.nan, np.nan], [5.0, 0.5, 1.0], [0.5, 0.5, -0.1]])
    cloud = merge_clouds([pts], [pose], CFG)
    idx, val = cloud.occupied()
    assert idx.tolist() == [[12, 12, 25]]
    assert val[0] == pytest.approx(1.0 + 0.5, rel=1e-6)  # range^2 = 0.25 + 0.25 + 1


def test_organized_float32_clouds_merge_like_flat_float64_ones():
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.5, -0.5, 0.8], [0.5, 0.5, 1.5], (424, 512, 3))
    pts[::7, ::5] = np.nan
    pose = _pose([1.0, 1.0, 2.5], [1.0, 1.2, 0.0])
    a = merge_clouds([pts.astype(np.float32)], [pose], CFG).intensity
    b = merge_clouds([pts.reshape(-1, 3)], [pose], CFG).intensity
    assert a.sum() > 1000
    # float32 may move a point that lies on a voxel face; the totals agree to 0.1 %
    assert a.sum() == pytest.approx(b.sum(), rel=1e-3)
    assert np.mean((a > 0) != (b > 0)) < 1e-3
    both = (a > 0) & (b > 0)
    assert np.mean(np.isclose(a[both], b[both], rtol=1e-4)) > 0.99


def test_bad_inputs_are_refused_with_clear_errors():
    with pytest.raises(InputError, match="2 clouds but 1 poses"):
        merge_clouds([np.zeros((1, 3)), np.zeros((1, 3))], [np.eye(4)], CFG)
    with pytest.raises(InputError, match="rigid"):
        merge_clouds([np.zeros((1, 3))], [np.diag([2.0, 1, 1, 1])], CFG)
    # lsn.geometry.validate_pose: the last row exactly 0 0 0 1, R R^T within POSE_TOLERANCE.
    bad_row = np.eye(4)
    bad_row[3, 2] = 1e-7
    with pytest.raises(InputError, match=r"poses\[0\] must be a rigid"):
        merge_clouds([np.zeros((1, 3))], [bad_row], CFG)
    nearly = np.eye(4)
    nearly[0, 1] = 0.4 * POSE_TOLERANCE  # R R^T off the identity by 0.4 tolerance: accepted
    merge_clouds([np.zeros((1, 3))], [nearly], CFG)
    nearly[0, 1] = 2 * POSE_TOLERANCE
    with pytest.raises(InputError, match="rigid"):
        merge_clouds([np.zeros((1, 3))], [nearly], CFG)
    with pytest.raises(InputError, match=r"clouds\[0\] must have shape"):
        merge_clouds([np.zeros((4, 2))], [np.eye(4)], CFG)
    with pytest.raises(InputError, match="volume_max"):
        MergeConfig(volume_min=(0, 0, 1), volume_max=(1, 1, 1))


def test_sums_by_key_equal_a_dense_bincount_bit_for_bit(monkeypatch):
    rng = np.random.default_rng(5)
    keys = rng.integers(0, 5000, 20000)  # many repeats, in no order
    weights = rng.uniform(0.1, 3.0, len(keys))
    unique, sums = sum_by_key(keys, weights, 5000)
    dense = np.bincount(keys, weights=weights, minlength=5000)
    assert np.array_equal(unique, np.flatnonzero(np.bincount(keys, minlength=5000)))
    assert np.array_equal(sums, dense[unique])  # the same additions in the same order
    monkeypatch.setattr(merge, "_MAX_TABLE", 100)  # grids too large for the table: np.unique, same answer
    u1, s1 = sum_by_key(keys, weights, 5000)
    assert np.array_equal(u1, unique) and np.array_equal(s1, sums)
    u0, s0 = sum_by_key(np.zeros(0, dtype=np.int64), np.zeros(0), 10)
    assert u0.shape == (0,) and s0.shape == (0,)


def test_cloud_is_sparse_and_gives_its_dense_grid_on_demand():
    grid = np.zeros((4, 5, 6))
    grid[1, 2, 3], grid[3, 4, 5], grid[0, 0, 1] = 2.5, 1.0, 0.5
    cloud = VoxelCloud.from_grid(grid, np.array([1.0, 2.0, 0.0]), 0.1)
    assert cloud.shape == (4, 5, 6)
    assert cloud.keys.tolist() == [1, (1 * 5 + 2) * 6 + 3, (3 * 5 + 4) * 6 + 5]
    assert cloud.values.tolist() == [0.5, 2.5, 1.0]
    assert np.array_equal(cloud.intensity, grid) and not cloud.intensity.flags.writeable
    idx, val = cloud.occupied()
    assert idx.tolist() == [[0, 0, 1], [1, 2, 3], [3, 4, 5]] and val.tolist() == [0.5, 2.5, 1.0]
    np.testing.assert_allclose(cloud.points()[0][1], [1.15, 2.25, 0.35])
    with pytest.raises(InputError, match="one value per key"):
        VoxelCloud(cloud.keys, cloud.values[:2], cloud.shape, cloud.origin, 0.1)
