"""A detector trained on analytic scenes (cylinders = people, boxes = furniture), shared by the rgbd tests."""

import numpy as np
import pytest

from lsn.rgbd.detector import RGBDFrame, SurfaceNormalDetector
from lsn.sim.analytic_rgbd import Camera, random_scene, render


def small_camera(rng: np.random.Generator) -> Camera:
    return Camera(height=float(rng.uniform(0.9, 1.5)), pitch_deg=float(rng.uniform(0, 20)), scale=0.5, noise=0.002)


@pytest.fixture(scope="session")
def analytic_frames() -> list[RGBDFrame]:
    rng = np.random.default_rng(0)
    frames = []
    for k in range(14):
        scene, cam = random_scene(rng, n_people=0 if k % 2 else 3, n_boxes=4, camera=small_camera(rng))
        cloud, pid, pose = render(scene, cam, rng)
        frames.append(RGBDFrame(cloud, pose, pid))
    return frames


@pytest.fixture(scope="session")
def analytic_detector(analytic_frames) -> SurfaceNormalDetector:
    return SurfaceNormalDetector().fit(analytic_frames)
