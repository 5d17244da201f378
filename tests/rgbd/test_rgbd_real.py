"""The shipped model on the four people-free real Kinect clouds: the floor is found, nobody is detected."""

import pytest

from lsn.io.cloud import read_cloud
from lsn.rgbd.detector import SurfaceNormalDetector

FILES = ["office1.pcd", "frame_20121214T142255.814212.pcd", "frame_20121214T142256.068683.pcd",
         "frame_20121214T142256.332395.pcd"]


@pytest.fixture(scope="module")
def default_detector():
    return SurfaceNormalDetector.default()


@pytest.mark.real_data
@pytest.mark.parametrize("name", FILES)
def test_no_person_in_people_free_real_clouds(name, real_file, default_detector):
    cloud = read_cloud(real_file("rgbd", "pcl", name), organized=True).points
    assert cloud.shape == (480, 640, 3)
    people = default_detector.detect(cloud, auto_floor=True)
    assert people == [], [(p.position.round(2).tolist(), p.score) for p in people]
    # the floor found lies below the camera (camera frame: y down), 0.5-2 m away
    pose = default_detector.last_pose_
    assert 0.5 < pose[2, 3] < 2.0
    assert pose[2, 1] < -0.6  # the floor normal (up) points against the camera's y (down) axis
    # and the ROI left something to look at: this is not an empty-input pass
    seg = default_detector.segment(cloud, pose)
    assert seg.n_clusters >= 2
