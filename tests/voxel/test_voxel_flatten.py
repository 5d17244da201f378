"""Flattening clusters into the layout of the real images: size, scaling, up is up."""

from __future__ import annotations

import numpy as np

from lsn.sim.analytic_voxel import SyntheticPerson, ceiling_sensors, render_frame
from lsn.voxel.clustering import ClusterConfig, candidate_clusters
from lsn.voxel.flatten import flatten_box, flatten_cluster
from lsn.voxel.merge import MergeConfig, merge_clouds
from lsn.voxel.training import read_labelled_images


def test_an_L_flattens_with_up_up_and_sums_along_the_third_axis():
    # An "L" in the xz plane: a vertical bar at x = 0 (z 0..9) and a foot along x at z = 0; 2 voxels deep in y.
    box = np.zeros((5, 2, 10))
    box[0, :, :] = 1.0
    box[:, :, 0] = 1.0
    box[0, 0, 9] = 3.0  # a bright voxel at the top of the bar
    xz, yz = flatten_box(box)
    assert xz.shape == (10, 5) and yz.shape == (10, 2)
    # Row 0 is the top: the bright voxel; the last row is the foot.
    assert xz[0, 0] == 1.0  # (3 + 1) scaled by the max, 4
    assert np.all(xz[-1] > 0) and np.all(xz[:-1, 1:] == 0)
    np.testing.assert_allclose(xz[1:-1, 0], 0.5)  # 2 voxels of 1 summed over y, over the max 4
    assert xz.min() == 0.0 and xz.max() == 1.0
    # yz sums over x: the foot row holds 5 voxels per column, the top row 1 + 3 in column 0.
    assert yz[-1, 0] == yz.max() == 1.0


def test_flattened_simulated_people_match_the_real_human_images(real_file):
    poses = ceiling_sensors()
    rng = np.random.default_rng(5)
    people = [SyntheticPerson(0, 4.0, 5.0, 1.75), SyntheticPerson(1, 6.0, 4.0, 1.6), SyntheticPerson(2, 5.0, 6.5, 1.9)]
    clouds, _ = render_frame(people, poses, rng, structures=[], camera=(256, 212, 70.6, 60.0))  # half-res: fast
    cands = candidate_clusters(merge_clouds(clouds, poses, MergeConfig()), ClusterConfig())
    assert len(cands) == 3
    folder = real_file("voxel", "dybedal")
    names = sorted(p.name for p in (folder / "Human").iterdir())[::8]  # every 8th Human image
    human = read_labelled_images(folder, [f"Human/{n}" for n in names]).images
    hs = np.array([im.shape[0] for im in human])
    ws = np.array([im.shape[1] for im in human])
    assert len(human) > 500
    for c in cands:
        for img in flatten_cluster(c):
            h, w = img.shape
            assert hs.min() <= h <= hs.max() and ws.min() <= w <= ws.max()
            # 4 cm voxels: image height = person height / 0.04 within two voxels
            true_h = min(people, key=lambda p: np.hypot(p.x - c.center[0], p.y - c.center[1])).height
            assert abs(h * 0.04 + 0.08 - true_h) <= 0.08  # the grid starts 0.08 m above the floor
            # Up is up: the widest row (shoulders and arms) in the upper half, and the ceiling sensors'
            # returns brightest in the top third (head and shoulders: 0.38-0.41 of the sum, the legs 0.27-0.28)
            assert np.argmax((img > 0).sum(axis=1)) < h / 2
            assert img[: h // 3].sum() > img[-(h // 3):].sum()
    # The real Human images the same way up: the bottom row occupied in nearly all (feet on the floor),
    # the top third brighter than the bottom third in most (medians 0.31 vs 0.27 of the sum)
    assert np.mean([im[-1].max() > 10 for im in human]) > 0.95
    top = np.array([im[: im.shape[0] // 3].sum(dtype=float) / im.sum() for im in human])
    low = np.array([im[-(im.shape[0] // 3):].sum(dtype=float) / im.sum() for im in human])
    assert np.median(top) > np.median(low) and np.mean(top > low) > 0.55
