"""Simulated laser recordings: leg-height clutter and its configuration."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.laser.segmentation import SegmentationConfig, segment_scans
from lsn.sim.laser import LEG_TRACKER_SCANNER, Laser2D
from lsn.sim.motion import free_floor_obstacles
from lsn.sim.scene import Scene
from lsn.studies.laser_sim import CLUTTER_KINDS, SimRecordingConfig, add_leg_height_clutter, simulate


def test_clutter_goes_on_free_floor_and_shows_up_as_small_clusters():
    scene = Scene("hall", bounds_min=np.array([-5.0, -5.0, 0.0]), bounds_max=np.array([5.0, 5.0, 2.6]))
    rng = np.random.default_rng(0)
    n = add_leg_height_clutter(scene, rng, 0.2)
    assert 15 <= n <= 25  # 0.2 per m^2 of 100 m^2
    names = [o.name for o in scene.objects]
    assert all(n.startswith("laser_clutter_") for n in names)
    assert {n.split("_")[3] for n in names} == set(CLUTTER_KINDS)
    # items keep 0.3 m from each other: footprints do not overlap between items
    rects = free_floor_obstacles(scene)
    assert len(rects) >= n
    laser = Laser2D(LEG_TRACKER_SCANNER)
    scan = laser.render(scene, laser.pose_at(0.0, 0.0, 0.3), np.random.default_rng(1)).scan
    seg = segment_scans([scan], SegmentationConfig())
    assert seg.n_clusters >= 5
    width = np.hypot(*(seg.points[seg.start + seg.count - 1] - seg.points[seg.start]).T)
    assert np.median(width) < 0.7  # posts, boxes, corners: small things, no walls here
    # clutter keeps off a walking path and the sensor's spot
    clear = Scene("hall", bounds_min=scene.bounds_min, bounds_max=scene.bounds_max)
    path = np.array([[-4.0, 0.0], [4.0, 0.0]])
    assert add_leg_height_clutter(clear, np.random.default_rng(2), 0.2, [path, np.array([[0.0, 3.0]])], clearance=0.5) >= 10
    for obj in clear.objects:
        v = obj.mesh.vertices[:, :2]
        assert np.abs(v[:, 1]).min() > 0.5 - 1e-9, obj.name
        assert np.hypot(v[:, 0], v[:, 1] - 3.0).min() > 0.5 - 1e-9, obj.name
    empty = Scene("hall", bounds_min=scene.bounds_min, bounds_max=scene.bounds_max)
    assert add_leg_height_clutter(empty, np.random.default_rng(0), 0.0) == 0 and not empty.objects


def test_clutter_is_configured_and_checked():
    with pytest.raises(InputError, match="clutter_per_m2"):
        SimRecordingConfig(clutter_per_m2=-0.1)
    with pytest.raises(InputError, match="mount_height_range"):
        SimRecordingConfig(mount_height_range=(0.5, 0.2))
    assert SimRecordingConfig(mount_height_range=[0.0, 0.0]).mount_height_range == (0.0, 0.0)  # from JSON / TOML
    with pytest.raises(InputError, match="scanner"):
        SimRecordingConfig(scanner="hokuyo")
    cfg = SimRecordingConfig(n_sequences=1, n_frames=1, scenes=("entrance",), clutter_per_m2=0.15, seed=3)
    plain = SimRecordingConfig(n_sequences=1, n_frames=1, scenes=("entrance",), clutter_per_m2=0.0, seed=3)
    seg = SegmentationConfig()
    n_clutter = segment_scans(simulate(cfg)[0].scans, seg).n_clusters
    n_plain = segment_scans(simulate(plain)[0].scans, seg).n_clusters
    assert n_plain > 0 and n_clutter > n_plain  # the clutter adds clusters (measured 29 vs 27)


def test_scanner_height_is_drawn_per_sequence_unless_fixed():
    base = dict(n_sequences=3, n_frames=1, n_people=0, scenes=("corridor",), clutter_per_m2=0.0, seed=1)
    drawn = [r.laser_pose[2, 3] for r in simulate(SimRecordingConfig(**base, mount_height_range=(0.2, 0.45)))]
    assert all(0.2 <= h <= 0.45 for h in drawn) and len(set(drawn)) == 3
    fixed = simulate(SimRecordingConfig(**base, mount_height_range=(0.0, 0.0), scanner="leg_tracker_footprint"))
    assert [r.laser_pose[2, 3] for r in fixed] == [LEG_TRACKER_SCANNER.mount_height] * 3
