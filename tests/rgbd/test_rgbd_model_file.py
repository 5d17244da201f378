"""Saved models: round trip gives the same people; foreign, tampered or mismatching files are refused."""

import dataclasses
import json

import numpy as np
import pytest

from lsn.errors import ModelFileError
from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.rgbd.features import FeatureConfig
from lsn.sim.analytic_rgbd import Camera, random_scene, render


def test_round_trip_and_refusals(analytic_detector, tmp_path):
    path = tmp_path / "rgbd.npz"
    analytic_detector.save(path)
    loaded = SurfaceNormalDetector.load(path)
    assert loaded.config == analytic_detector.config
    assert loaded.training_ == analytic_detector.training_
    scene, cam = random_scene(np.random.default_rng(3), 3, camera=Camera(scale=0.5))
    cloud, _, pose = render(scene, cam)
    a = analytic_detector.detect(cloud, pose=pose)
    b = loaded.detect(cloud, pose=pose)
    assert len(a) == len(b) >= 1
    for p, q in zip(a, b):
        np.testing.assert_allclose(p.position, q.position)
        assert p.score == q.score
    # numpy predictor == sklearn on this detector's features
    seg = analytic_detector.segment(cloud, pose)
    np.testing.assert_allclose(
        loaded.classifier_.predict_proba(seg.features),
        analytic_detector.classifier_.sklearn_.predict_proba(seg.features)[:, 1],
        atol=1e-12,
    )
    # a pipeline with other feature settings is refused; other neighbourhood methods are fine
    other = dataclasses.replace(SurfaceNormalConfig(), features=FeatureConfig(bins=8))
    with pytest.raises(ModelFileError, match="features"):
        SurfaceNormalDetector.load(path, other)
    paper_methods = dataclasses.replace(
        SurfaceNormalConfig(),
        normals=dataclasses.replace(SurfaceNormalConfig().normals, method="knn"),
    )
    assert SurfaceNormalDetector.load(path, paper_methods).config.normals.method == "knn"
    # edited metadata (another detector) is refused
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["meta_json"].tobytes())
    meta["detector"] = "SomethingElse"
    arrays["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    bad = tmp_path / "bad.npz"
    with open(bad, "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ModelFileError):
        SurfaceNormalDetector.load(bad)
