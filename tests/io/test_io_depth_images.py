"""lsn.io.depth and lsn.io.images: back-projection, depth PNGs, the voxel image folders."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from lsn.errors import DataFileError, InputError
from lsn.geometry import KINECT_V1, CameraIntrinsics
from lsn.io.cloud import read_cloud
from lsn.io.depth import depth_to_cloud, read_depth_image
from lsn.io.images import list_labelled_images, read_gray_image, read_image_list

VOXEL = ("voxel", "dybedal")


# ------------------------------------------------------------------ depth


def test_depth_to_cloud_known_pixels():
    depth = np.full((480, 640), 2000, dtype=np.uint16)  # 2 m in millimetres
    depth[10, 20] = 0
    cloud = depth_to_cloud(depth, KINECT_V1, depth_scale=0.001)
    assert cloud.shape == (480, 640, 3)
    assert np.isnan(cloud[10, 20]).all()
    np.testing.assert_allclose(cloud[0, 0], [-319.5 * 2 / 525, -239.5 * 2 / 525, 2.0])
    np.testing.assert_allclose(cloud[479, 639], [319.5 * 2 / 525, 239.5 * 2 / 525, 2.0])
    # a pixel right of and below the centre is at +x (right), +y (down)
    assert cloud[300, 400, 0] > 0 and cloud[300, 400, 1] > 0
    flat = depth_to_cloud(depth, depth_scale=0.001, organized=False)  # KINECT_V1 by default
    assert flat.shape == (480 * 640 - 1, 3) and np.isfinite(flat).all()


def test_depth_to_cloud_invalid_values_and_arguments():
    depth = np.array([[1.0, 0.0, np.nan], [np.inf, -1.0, 3.0]])
    unit = CameraIntrinsics(width=3, height=2, fx=1.0, fy=1.0, cx=0.0, cy=0.0)
    cloud = depth_to_cloud(depth, unit)
    assert np.isfinite(cloud).all(-1).tolist() == [[True, False, False], [False, False, True]]
    np.testing.assert_allclose(cloud[1, 2], [2 * 3.0, 1 * 3.0, 3.0])
    with pytest.raises(InputError, match=r"\(h, w\) image"):
        depth_to_cloud(np.zeros(5), unit)
    with pytest.raises(InputError, match="fx must be finite and > 0"):
        CameraIntrinsics(width=3, height=2, fx=0.0, fy=1.0, cx=0.0, cy=0.0)
    with pytest.raises(InputError, match="depth image is 3x2 px but the intrinsics are for 640x480"):
        depth_to_cloud(depth)
    with pytest.raises(InputError, match="depth_scale must be finite and > 0"):
        depth_to_cloud(depth, unit, depth_scale=0.0)
    with pytest.raises(InputError, match="must be a lsn.geometry.CameraIntrinsics, got float"):
        depth_to_cloud(depth, 525.0)


def test_depth_of_shared_cloud_reprojects_to_it(real_file):
    # the z channel of a real Kinect cloud, back-projected with the Kinect intrinsics, is that cloud
    c = read_cloud(real_file("rgbd", "pcl", "frame_20121214T142256.068683.pcd"), organized=True)
    again = depth_to_cloud(c.points[..., 2], KINECT_V1)
    assert np.array_equal(np.isnan(again), np.isnan(c.points))
    ok = c.valid()
    # within half a pixel of the ray at the measured depth (<= 2 mm at these 0.7-1.7 m)
    assert np.abs(again[ok] - c.points[ok]).max() < 0.5 / 525 * np.nanmax(c.points[..., 2]) + 1e-6


def test_read_depth_png_round_trip(tmp_path):
    mm = np.arange(12, dtype=np.uint16).reshape(3, 4) * 500
    path = tmp_path / "d.png"
    Image.fromarray(mm).save(path)
    depth = read_depth_image(path)
    assert depth.shape == (3, 4) and np.isnan(depth[0, 0])
    np.testing.assert_allclose(depth.reshape(-1)[1:], mm.reshape(-1)[1:] / 1000.0)
    rgb = tmp_path / "rgb.png"
    Image.fromarray(np.zeros((3, 4, 3), dtype=np.uint8)).save(rgb)
    with pytest.raises(DataFileError, match="must have one channel"):
        read_depth_image(rgb)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"\x89PNG garbage")
    with pytest.raises(DataFileError, match=r"junk\.png: not an image"):
        read_depth_image(junk)
    with pytest.raises(DataFileError, match="no such file"):
        read_depth_image(tmp_path / "none.png")


# ------------------------------------------------------------------ grey images


@pytest.fixture(scope="session")
def voxel_images(real_file) -> list[tuple[object, int]]:
    return list_labelled_images(real_file(*VOXEL))


def test_voxel_folders_counts(voxel_images):
    labels = np.array([label for _, label in voxel_images])
    assert (labels == 1).sum() == 4715 and (labels == 0).sum() == 6805
    assert all(p.parent.name == ("Human" if label else "NotHuman") for p, label in voxel_images)
    assert all(p.suffix == ".jpg" for p, _ in voxel_images)


def test_every_voxel_image_reads_as_grey_in_unit_range(voxel_images):
    shapes = []
    peaks = []
    for path, _ in voxel_images:
        img = read_gray_image(path)
        assert img.ndim == 2 and img.dtype == np.float64
        assert 0.0 <= img.min() and img.max() <= 1.0
        shapes.append(img.shape)
        peaks.append(img.max())
    h, w = np.array(shapes).T
    # the README's 7-50 px wide, 14-48 px high, give or take a few outliers
    assert w.min() == 7 and h.min() == 14 and w.max() <= 51 and h.max() <= 59
    assert np.percentile(h, 99) <= 48
    # min-max scaled before JPEG: almost every crop reaches (near) white
    assert np.median(peaks) == 1.0 and min(peaks) > 0.8


def test_indoor_first_set_list(real_file, voxel_images):
    listed = read_image_list(real_file(*VOXEL, "indoor_first_set.txt"))
    labels = np.array([label for _, label in listed])
    assert len(listed) == 3061 and (labels == 1).sum() == 1105 and (labels == 0).sum() == 1956
    assert set(listed) <= set(voxel_images)
    assert not any(p.name.startswith("od") for p, _ in listed)  # indoor only


def test_image_errors(tmp_path, real_file):
    src = real_file(*VOXEL, "Human", "picXz_100_46.jpg").read_bytes()
    cut = tmp_path / "cut.jpg"
    cut.write_bytes(src[: len(src) // 2])
    with pytest.raises(DataFileError, match=r"cut\.jpg: cannot read the image, truncated or corrupt"):
        read_gray_image(cut)
    junk = tmp_path / "junk.jpg"
    junk.write_bytes(b"\x00" * 100)
    with pytest.raises(DataFileError, match=r"junk\.jpg: not an image"):
        read_gray_image(junk)
    with pytest.raises(DataFileError, match=r"none\.jpg: no such image file"):
        read_gray_image(tmp_path / "none.jpg")
    (tmp_path / "Human").mkdir()
    with pytest.raises(DataFileError, match=r"no class folder 'NotHuman' \(sub-folders: \['Human'\]\)"):
        list_labelled_images(tmp_path)
    lst = tmp_path / "list.txt"
    lst.write_text("Human/a.jpg\nCat/b.jpg\n")
    with pytest.raises(DataFileError, match="line 2 'Cat/b.jpg' is not in a class folder"):
        read_image_list(lst)
    lst.write_text("Human/a.jpg\n")
    with pytest.raises(DataFileError, match=r"1 listed images do not exist"):
        read_image_list(lst)


def test_grey_conversion_of_colour_and_16_bit(tmp_path):
    rgb = np.zeros((2, 2, 3), dtype=np.uint8)
    rgb[0, 0] = 255
    Image.fromarray(rgb).save(tmp_path / "c.png")
    img = read_gray_image(tmp_path / "c.png")
    assert img[0, 0] == pytest.approx(1.0) and img[1, 1] == 0.0
    Image.fromarray(np.array([[0, 65535]], dtype=np.uint16)).save(tmp_path / "s.png")
    np.testing.assert_array_equal(read_gray_image(tmp_path / "s.png"), [[0.0, 1.0]])
