"""Features: histograms of a known set of normals, width and depth in the viewing frame."""

import numpy as np

from lsn.rgbd.features import FeatureConfig, cluster_features, feature_names


def test_histograms_width_depth_of_a_wall_patch_facing_the_sensor():
    # a vertical patch 0.6 m wide (along y), 2 m in front of the sensor at the origin
    y, z = np.meshgrid(np.linspace(-0.3, 0.3, 21), np.linspace(0.5, 0.7, 5))
    pts = np.c_[np.full(y.size, 2.0), y.ravel(), z.ravel()]
    normals = np.tile([-1.0, 0.0, 0.0], (len(pts), 1))  # towards the sensor
    labels = np.zeros(len(pts), dtype=int)
    cfg = FeatureConfig(bins=4)
    f = cluster_features(pts, normals, labels, 1, np.array([0.0, 0.0, 1.0]), cfg)
    names = feature_names(cfg)
    assert f.shape == (1, len(names)) == (1, 14)
    row = dict(zip(names, f[0]))
    # n.u = +1 (towards the sensor) -> last u bin; n.v = 0 -> bin 2 of [-1,1] in 4 bins; n.z = 0 -> bin 2
    assert row["nu_03"] == 1.0 and row["nv_02"] == 1.0 and row["nz_02"] == 1.0
    assert sum(row[f"nu_{b:02d}"] for b in range(4)) == 1.0
    assert abs(row["width"] - 0.6) < 1e-12
    assert abs(row["depth"]) < 1e-12


def test_extra_features_and_two_clusters():
    rng = np.random.default_rng(0)
    a = rng.normal([2.0, 0.0, 1.0], 0.05, (50, 3))
    b = rng.normal([3.0, 1.0, 0.2], 0.05, (30, 3))
    pts = np.concatenate([a, b])
    nrm = np.tile([0.0, 0.0, 1.0], (80, 1))
    labels = np.r_[np.zeros(50, int), np.ones(30, int)]
    cfg = FeatureConfig(bins=5, extra=True)
    f = cluster_features(pts, nrm, labels, 2, np.zeros(3), cfg)
    row = [dict(zip(feature_names(cfg), r)) for r in f]
    assert row[0]["n_points"] == 50 and row[1]["n_points"] == 30
    assert abs(row[0]["mean_height"] - a[:, 2].mean()) < 1e-12
    assert abs(row[1]["distance"] - np.hypot(*b[:, :2].mean(0))) < 1e-12
    assert abs(row[0]["height_span"] - np.ptp(a[:, 2])) < 1e-12
    assert row[0]["nz_04"] == 1.0
