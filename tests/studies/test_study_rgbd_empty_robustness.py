"""The robustness study of "nobody here" on the real people-free clouds (experiments/rgbd_empty_robustness.py)."""

import numpy as np
import pytest

from lsn.studies import experiment
from lsn.studies.experiment import read_csv
from lsn.studies.rgbd_composite import empty_frames, jittered_empty_frames, load_backgrounds

pytestmark = pytest.mark.real_data


def test_no_perturbation_at_full_resolution_is_the_background_itself(real_data):
    bg = load_backgrounds(["office"])
    plain = empty_frames(bg)[0].frame
    same = jittered_empty_frames(bg, 1, tilt_deg=0.0, height=0.0, shift=0.0)[0].frame
    np.testing.assert_array_equal(same.points, plain.points)
    np.testing.assert_array_equal(same.pose, plain.pose)
    assert same.intrinsics == plain.intrinsics


def test_half_resolution_keeps_every_second_pixel_and_scales_the_intrinsics(real_data):
    bg = load_backgrounds(["office"])
    full = bg[0]
    for offset in (0, 1):
        f = jittered_empty_frames(bg, 1, tilt_deg=0.0, height=0.0, shift=0.0, stride=2, offset=offset)[0].frame
        assert f.points.shape == (240, 320, 3)
        np.testing.assert_array_equal(f.points, full.points[offset::2, offset::2])
        k = f.intrinsics
        assert (k.width, k.height, k.fx) == (320, 240, full.intrinsics.fx / 2)
        # a pixel's ray is the same through either intrinsics: pixel (u, v) here is (2u + offset, 2v + offset) there
        assert 2 * k.cx + offset == pytest.approx(full.intrinsics.cx)
    poses = [f.frame.pose for f in jittered_empty_frames(bg, 5, seed=3)]
    for p in poses:  # the perturbed floor is still a floor: a rigid transform, tilted a little
        np.testing.assert_allclose(p[:3, :3] @ p[:3, :3].T, np.eye(3), atol=1e-12)
        tilt = np.degrees(np.arccos(np.clip((p[:3, :3] @ full.pose[:3, :3].T)[2, 2], -1, 1)))
        assert tilt < 2.0
    assert len({p.tobytes() for p in poses}) == 5


def test_the_quick_study_writes_its_table(real_data, tmp_path):
    assert experiment.run("rgbd_empty_robustness", ["--quick", "--out", str(tmp_path)]) == 0
    rows = read_csv(tmp_path / "robustness.csv")
    assert [(r["resolution"], r["floor"]) for r in rows] == [
        ("640x480", "its own, as found"), ("640x480", "perturbed"), ("320x240 (phase 0)", "perturbed"),
        ("320x240 (phase 1)", "perturbed"), ("213x160", "perturbed")]
    # the first row is what tests/rgbd/test_rgbd_presets_real.py checks: nobody in office1 with its own floor
    assert rows[0]["false_people"] == "0"
    for r in rows:
        assert int(r["frames_with_false_people"]) <= int(r["false_people"])
        assert float(r["false_people_per_frame"]) == pytest.approx(int(r["false_people"]) / int(r["frames"]))
