"""An organised cloud much coarser than the frames the shipped RGB-D model learnt from gets a warning."""

import logging
import math

import numpy as np
import pytest

from lsn.rgbd.detector import TRAINED_PIXEL_DEG, SurfaceNormalDetector, pixel_step_deg


def _wall(width: int, height: int, f: float, depth: float = 3.0) -> np.ndarray:
    """A flat wall ``depth`` m in front of a pinhole camera (optical frame), one point a pixel, a few holes."""
    u, v = np.meshgrid(np.arange(width) - (width - 1) / 2, np.arange(height) - (height - 1) / 2)
    pts = np.stack([u / f * depth, v / f * depth, np.full(u.shape, depth)], axis=-1)
    pts[::7, ::5] = np.nan
    return pts


def test_the_pixel_step_is_the_angle_between_neighbouring_rays():
    vga = pixel_step_deg(_wall(640, 480, 525.0))
    # within 10 % of the centre pixel's angle (pixels off the centre subtend less: the median lies below it)
    assert 0.9 * math.degrees(math.atan(1 / 525.0)) < vga < math.degrees(math.atan(1 / 525.0))
    assert vga == pytest.approx(TRAINED_PIXEL_DEG, abs=1e-4)  # the constant is this measure of the training frames
    assert pixel_step_deg(_wall(320, 240, 262.5)) / vga == pytest.approx(2.0, rel=0.01)  # half the pixels: twice
    assert pixel_step_deg(_wall(640, 480, 525.0, depth=1.0)) == pytest.approx(vga, rel=1e-6)  # rays, not distances
    kinect_v2 = pixel_step_deg(_wall(512, 424, 366.0))
    assert 1.3 < kinect_v2 / vga < 1.5  # not warned about (COARSE_PIXELS)


def test_a_cloud_without_returns_has_no_pixel_step():
    assert pixel_step_deg(np.full((48, 64, 3), np.nan)) is None
    assert pixel_step_deg(np.zeros((0, 640, 3))) is None
    assert pixel_step_deg(np.ones((480, 1, 3))) is None


@pytest.mark.parametrize("shape", [(0, 640, 3), (1, 1, 3)])
def test_a_degenerate_organised_cloud_is_refused_clearly(shape):
    from lsn.errors import InputError

    with pytest.raises(InputError, match="finite point"):
        SurfaceNormalDetector.default().detect(np.ones(shape), pose=np.eye(4))


def test_a_one_column_organised_cloud_has_no_pixel_step_and_is_detected_in():
    assert SurfaceNormalDetector.default().detect(np.ones((480, 1, 3)), pose=np.eye(4)) == []


@pytest.mark.real_data
def test_a_half_resolution_cloud_is_warned_about_once_and_a_full_one_not(real_file, caplog):
    from lsn.io.cloud import read_cloud

    cloud = read_cloud(real_file("rgbd", "pcl", "office1.pcd"), organized=True).points
    det = SurfaceNormalDetector.default()
    with caplog.at_level(logging.WARNING, logger="lsn.rgbd.detector"):
        det.detect(cloud, auto_floor=True)
        assert not caplog.records
        det.detect(cloud[::2, ::2], auto_floor=True)
        det.detect(cloud[1::2, 1::2], auto_floor=True)  # the same shape: no second warning
    assert len(caplog.records) == 1
    msg = caplog.records[0].getMessage()
    assert "320x240" in msg and "0.20 deg a pixel" in msg


@pytest.mark.real_data
def test_a_model_trained_at_the_coarser_resolution_and_an_unfitted_detector_say_nothing(real_file, caplog):
    from lsn.io.cloud import read_cloud

    half = read_cloud(real_file("rgbd", "pcl", "office1.pcd"), organized=True).points[::2, ::2]
    det = SurfaceNormalDetector.default()
    det.training_ = {**det.training_, "pixel_deg_max": 0.2}  # as `lsn train rgbd` records it for 320x240 frames
    unfitted = SurfaceNormalDetector(det.config)
    with caplog.at_level(logging.WARNING, logger="lsn.rgbd.detector"):
        det.detect(half, auto_floor=True)
        unfitted.segment(half, det.last_pose_)  # what training does with every frame
    assert not caplog.records
