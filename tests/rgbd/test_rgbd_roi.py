"""Region of interest: distance and height bounds, NaN / inf dropped, indices kept."""

import numpy as np

from lsn.rgbd.roi import RoiConfig, crop


def test_roi_bounds_and_indices():
    pose = np.eye(4)
    pose[2, 3] = 1.0  # sensor 1 m above the floor, axes of the floor frame
    # floor-frame points: (x, y, z) with the sensor at (0, 0, 1)
    pts_floor = np.array(
        [
            [0.3, 0.0, 0.5],  # too near (0.3 m)
            [1.0, 0.0, 0.5],  # kept
            [4.9, 0.0, 1.9],  # kept
            [3.0, 4.1, 0.5],  # 5.08 m horizontally: too far
            [2.0, 0.0, -0.01],  # below the floor
            [2.0, 0.0, 2.01],  # too high
            [np.nan, 0.0, 0.5],
            [np.inf, 0.0, 0.5],
            [2.0, 1.0, 0.0],  # on the floor: kept (0 <= z)
        ]
    )
    pts_sensor = pts_floor - [0, 0, 1.0]
    kept, idx = crop(pts_sensor, pose, RoiConfig())
    np.testing.assert_array_equal(idx, [1, 2, 8])
    np.testing.assert_allclose(kept, pts_floor[[1, 2, 8]])


def test_roi_range_mode_counts_height_too():
    pose = np.eye(4)
    pose[2, 3] = 1.0
    # 4.9 m ahead and 1 m below the sensor: horizontal 4.9 (kept), range 5.0001 (dropped)
    p = np.array([[4.9, 0.0, -1.0]])
    assert len(crop(p, pose, RoiConfig())[1]) == 1
    assert len(crop(p, pose, RoiConfig(distance="range"))[1]) == 0


def test_roi_split_over_a_thread_pool_gives_the_same_points():
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(3)
    pts = rng.uniform([-4, -1.5, 0], [4, 1.5, 7], size=(120_000, 3))
    pts[::97] = np.nan
    pose = np.eye(4)
    pose[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]  # camera y down -> floor z up
    pose[2, 3] = 1.2
    with ThreadPoolExecutor(1) as pool:
        a, ia = crop(pts, pose, RoiConfig(), pool=pool)
    b, ib = crop(pts, pose, RoiConfig())
    assert len(ia) > 10_000
    np.testing.assert_array_equal(ia, ib)
    np.testing.assert_array_equal(a, b)
