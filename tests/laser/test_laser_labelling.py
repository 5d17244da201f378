"""Automatic labelling from camera masks: projection, the depth check, the simulator provider, Mask R-CNN refusals."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import DataFileError, InputError, OptionalDependencyError
from lsn.geometry import CameraIntrinsics
from lsn.laser.labelling import (
    LabellingConfig,
    MaskRCNNMasks,
    PersonMasks,
    SimulatorMasks,
    agreement,
    label_clusters,
    project,
)
from lsn.laser.segmentation import SegmentationConfig, segment_scan
from lsn.sim.analytic_laser import Scene2D, cast

# Camera 0.3 m above the laser, looking along the laser's x axis: optical z = laser x,
# optical x = -laser y, optical y = -(laser z) + 0.3 (image rows grow downwards).
T = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.3], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
CAM = CameraIntrinsics(fx=100.0, fy=100.0, cx=79.5, cy=59.5, width=160, height=120)


def test_projection_of_known_points():
    uv, z = project(np.array([[2.0, 0.0], [2.0, 0.5], [-1.0, 0.0]]), T, CAM)
    np.testing.assert_allclose(uv[0], [79.5, 59.5 + 100 * 0.3 / 2.0])
    np.testing.assert_allclose(uv[1], [79.5 - 100 * 0.5 / 2.0, 59.5 + 15.0])
    assert np.isnan(uv[2]).all() and z[2] < 0  # behind the camera
    np.testing.assert_allclose(z[:2], [2.0, 2.0])


def _leg_scene():
    scan, hit = cast(Scene2D(circles=[[2.0, 0.2, 0.06]], segments=[[3.0, -1.5, 3.0, 1.5]]))
    seg = segment_scan(scan, SegmentationConfig(max_width=5.0))
    truth = np.array([int(np.all(hit[seg.beam[a:a + c]] == 0)) for a, c in zip(seg.start, seg.count)])
    return seg, truth


def test_mask_and_depth_decide_the_label():
    seg, truth = _leg_scene()
    assert truth.sum() == 1
    # a person mask over the leg's columns, at the leg's depth; the wall behind it at 3 m
    uv, _ = project(seg.points, T, CAM)
    leg = np.flatnonzero(truth)[0]
    cols = uv[seg.start[leg] : seg.start[leg] + seg.count[leg], 0]
    labels = np.full((120, 160), -1)
    depth = np.full((120, 160), 3.0)
    c0, c1 = int(np.floor(cols.min())) - 1, int(np.ceil(cols.max())) + 1
    labels[:, c0:c1] = 7
    depth[:, c0:c1] = 1.95
    masks = SimulatorMasks([labels], [depth])
    auto = label_clusters(seg, masks, T, CAM, LabellingConfig())
    in_view = auto >= 0
    np.testing.assert_array_equal(auto[in_view], truth[in_view])
    assert auto[leg] == 1
    # the mask is drawn over the wall too (as a person standing in front of it would be): depth rejects the wall
    labels[:, :] = 7
    depth2 = np.where(labels >= 0, 1.95, np.nan)
    auto2 = label_clusters(seg, SimulatorMasks([labels], [depth2]), T, CAM, LabellingConfig())
    assert auto2[leg] == 1 and np.all(auto2[(truth == 0) & (auto2 >= 0)] == 0)
    no_depth = label_clusters(seg, SimulatorMasks([labels], None), T, CAM, LabellingConfig())
    assert np.all(no_depth[no_depth >= 0] == 1)  # the mask alone calls everything in view a leg
    # clusters outside the camera's view stay unlabelled
    assert np.all(auto[np.abs(seg.centroids()[:, 1]) > 1.4] == -1)
    ag = agreement(auto, truth)
    assert ag["tp"] == 1 and ag["fp"] == 0 and ag["agreement"] == 1.0


def test_simulator_masks_label_simulated_legs():
    from lsn.laser.segmentation import segment_scans
    from lsn.studies.laser_sim import SimRecordingConfig, simulate, truth_labels

    rec = simulate(SimRecordingConfig(n_sequences=1, n_frames=4, camera=True, camera_scale=0.4, seed=3))[0]
    seg = segment_scans(rec.scans, SegmentationConfig())
    auto = label_clusters(seg, SimulatorMasks(rec.masks, rec.depths), rec.laser_to_camera, rec.intrinsics, LabellingConfig())
    ag = agreement(auto, truth_labels(seg, rec.person_id))
    assert ag["labelled"] > 20 and ag["tp"] >= 4
    # measured here: agreement 0.946, precision 0.867 (the full study, 2,127 clusters: 0.948 / 0.907)
    assert ag["agreement"] > 0.9 and ag["precision"] > 0.75


def test_mask_rcnn_never_downloads_and_says_what_is_missing(tmp_path):
    with pytest.raises(DataFileError, match="never downloads"):
        MaskRCNNMasks(tmp_path / "missing.pth", [])
    fake = tmp_path / "weights.pth"
    fake.write_bytes(b"\x00" * 10)
    try:
        import torchvision  # noqa: F401
    except ImportError:
        with pytest.raises(OptionalDependencyError, match="torchvision"):
            MaskRCNNMasks(fake, [])
    else:
        from lsn.errors import ModelFileError

        with pytest.raises(ModelFileError, match="not Mask R-CNN"):
            MaskRCNNMasks(fake, [])


def test_bad_masks():
    seg, _ = _leg_scene()
    with pytest.raises(InputError, match=r"shape \(10, 10\), the camera model \(120, 160\)"):
        label_clusters(seg, SimulatorMasks([np.zeros((10, 10))], None), T, CAM, LabellingConfig())
    with pytest.raises(InputError, match="1 scans but only 0 mask frames"):
        label_clusters(seg, SimulatorMasks([], None), T, CAM, LabellingConfig())
    assert PersonMasks(np.zeros((2, 2))).depth is None
