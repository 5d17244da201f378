"""Simulated training frames: kinds, labels and sample counts as the paper's capture procedure."""

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.rgbd.detector import TRAINED_PIXEL_DEG, SurfaceNormalDetector
from lsn.studies.rgbd_training import TrainingConfig, simulate_frames, training_set


def test_frames_of_each_kind_and_their_samples():
    cfg = TrainingConfig(n_negative_frames=1, n_room_negative_frames=1, n_positive_frames=2, n_placement_frames=0, seed=3)
    frames = list(simulate_frames(cfg))
    kinds = [kind for kind, _ in frames]
    assert kinds.count("negative") == 2 and kinds.count("positive") == 2
    for kind, f in frames:
        assert f.points.shape == (480, 640, 3) and f.person_id.shape == (480, 640)
        has_people = (f.person_id >= 0).any()
        assert has_people == (kind == "positive") == (len(f.people) > 0)
    x, y, counts = training_set(SurfaceNormalDetector(), cfg)
    assert counts["negative_frames"] == 2 and counts["positive_frames"] == 2
    # the truth images show one and two people in the two positive frames (seed 3); a person in sight
    # spans six or more 25 cm layers, and three or more give a clear person cluster (measured 7 and 23)
    visible = [len(np.unique(f.person_id[f.person_id >= 0])) for kind, f in frames if kind == "positive"]
    assert visible == [1, 2]
    assert counts["positives"] >= 3 * sum(visible)
    assert counts["negatives_from_empty_rooms"] > 0 and counts["negatives_from_people_frames"] > 0
    # each clear cluster is one sample, labelled 0 or 1; the ambiguous ones are left out
    assert counts["positives"] + counts["negatives_from_empty_rooms"] + counts["negatives_from_people_frames"] == len(y)
    assert set(np.unique(y).tolist()) == {0, 1}
    assert x.shape[0] == len(y) and np.isfinite(x).all()
    # the coarsest pixels of the frames (Kinect v1 640x480, 525 px), which the model keeps so that the detector
    # warns about clouds much coarser than them; the median over the pixels that returned, within 3 % of a full frame's
    assert counts["pixel_deg_max"] == pytest.approx(TRAINED_PIXEL_DEG, rel=0.03)
    # a seed fixes the set
    x2, y2, _ = training_set(SurfaceNormalDetector(), cfg)
    np.testing.assert_array_equal(y, y2)
    np.testing.assert_allclose(x, x2)


def test_placement_frames_cover_the_three_placements_and_both_sensors():
    from lsn.studies.rgbd_training import SENSORS, placement_training_frames

    frames = list(placement_training_frames(6, np.random.default_rng(4)))
    kinds = [kind for kind, _ in frames]
    assert kinds == ["negative", "mixed"] * 3  # every other frame holds people
    heights = [f.pose[2, 3] for _, f in frames]
    # frame k uses placement k mod 3: robot 0.6-1.5 m, tripod 1.2-1.9 m, elevated 2-3.5 m
    assert all(0.6 <= h <= 1.5 for h in heights[0::3]) and all(1.2 <= h <= 1.9 for h in heights[1::3])
    assert all(2.0 <= h <= 3.5 for h in heights[2::3])
    for kind, f in frames:
        assert ((f.person_id >= 0).any()) == (kind == "mixed")
        assert f.intrinsics in {c.intrinsics for c in SENSORS.values()}
    cfg = TrainingConfig(n_negative_frames=0, n_room_negative_frames=1, n_positive_frames=1, n_placement_frames=2, seed=5)
    assert [k for k, _ in simulate_frames(cfg)] == ["negative", "negative", "mixed", "positive"]


def test_training_frames_take_the_cameras_asked_for():
    from lsn.studies.rgbd_training import CAMERAS, TrainingConfig, simulate_frames

    small = {"n_negative_frames": 3, "n_room_negative_frames": 3, "n_positive_frames": 3, "n_placement_frames": 3}
    plain = [f.points.shape[:2] for _, f in simulate_frames(TrainingConfig(**small))]
    assert set(plain) == {(480, 640)}  # the Kinect v1 (and the Xtion's 640x480 in the placement frames)
    mixed = [f.points.shape[:2] for _, f in simulate_frames(TrainingConfig(**small, sensors=("kinect_v2",)))]
    assert (424, 512) in mixed and (480, 640) in mixed
    assert CAMERAS["kinect_v2"].intrinsics.width == 512
    with pytest.raises(InputError, match="sensors"):
        TrainingConfig(sensors=("kinect_v3",))
