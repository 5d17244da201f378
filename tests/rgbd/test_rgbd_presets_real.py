"""Every shipped RGB-D preset on the four real people-free Kinect clouds.

A preset the shipped model fits finds nobody in any of them; a preset it does not fit is refused
with the setting named, its description says which model it needs, and its pipeline, with a model
trained for it (on the tiny analytic frames), runs end to end on each cloud: the floor under the
camera, clusters in the region of interest.
"""

import re

import pytest

from lsn.config import PIPELINES_DIR, load_toml, pipeline_names
from lsn.errors import ModelFileError
from lsn.io.cloud import read_cloud
from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import SurfaceNormalDetector

FILES = ["office1.pcd", "frame_20121214T142255.814212.pcd", "frame_20121214T142256.068683.pcd",
         "frame_20121214T142256.332395.pcd"]
PRESETS = pipeline_names("rgbd_")


def test_every_rgbd_preset_is_covered():
    assert {"rgbd_default", "rgbd_fast", "rgbd_paper"} <= set(PRESETS)


@pytest.fixture(scope="module")
def clouds(real_file):
    return {name: read_cloud(real_file("rgbd", "pcl", name), organized=True).points for name in FILES}


@pytest.mark.real_data
@pytest.mark.parametrize("preset", PRESETS)
def test_preset_finds_nobody_in_the_real_clouds_or_names_the_model_it_needs(preset, clouds, analytic_frames):
    path = PIPELINES_DIR / f"{preset}.toml"
    config = load_toml(SurfaceNormalConfig, path)
    try:
        detector = SurfaceNormalDetector.default(config)
    except ModelFileError as exc:
        # the refusal names the setting (section.key = value) and the preset says which model to train
        assert re.search(r"\b[a-z]+\.[a-z_]+ = ", str(exc)), str(exc)
        assert f"lsn train rgbd --pipeline {preset}" in path.read_text()
        detector = SurfaceNormalDetector(config).fit(analytic_frames)
        for name, cloud in clouds.items():
            detector.detect(cloud, auto_floor=True)
            pose = detector.last_pose_
            assert 0.5 < pose[2, 3] < 2.0 and pose[2, 1] < -0.6, name  # the floor lies under the camera
            assert detector.segment(cloud, pose).n_clusters >= 2, name
        return
    for name, cloud in clouds.items():
        people = detector.detect(cloud, auto_floor=True)
        assert people == [], (name, [(p.floor_position.round(2).tolist(), round(p.score, 2)) for p in people])
