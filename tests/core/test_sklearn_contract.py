"""The three detectors keep scikit-learn's estimator contract.

``get_params`` / ``set_params`` and ``sklearn.base.clone`` (an unfitted copy with the same
parameters); ``__init__`` stores its keyword arguments and nothing else; the fitted state is
in attributes ending in ``_``, and only the fitted state; ``NotFittedError`` (scikit-learn's)
before ``fit`` or ``load``.
"""

from __future__ import annotations

import dataclasses
import importlib.util

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted

from lsn.errors import LsnError
from lsn.laser.classifiers import ClassifierConfig
from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector
from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import SurfaceNormalDetector
from lsn.rgbd.features import feature_names
from lsn.scan import LaserScan

torch_or_skip = pytest.mark.skipif(importlib.util.find_spec("torch") is None, reason="the voxel CNN needs torch (the cnn extra)")
DETECTORS = ["rgbd", "laser", pytest.param("voxel", marks=torch_or_skip)]

# What fit / load leave on each detector besides its parameters.
FITTED = {
    "rgbd": {"classifier_", "feature_names_", "training_"},
    "laser": {"classifier_", "person_classifier_", "feature_names_", "training_info_", "lsn_version_"},
    "voxel": {"classifier_"},
}


def _cls(name: str) -> type:
    if name == "voxel":
        from lsn.voxel.detector import VoxelCnnDetector

        return VoxelCnnDetector
    return {"rgbd": SurfaceNormalDetector, "laser": LaserLegDetector}[name]


def _other_config(name: str):
    """A non-default config of the detector."""
    if name == "rgbd":
        c = SurfaceNormalConfig()
        return dataclasses.replace(c, decision=dataclasses.replace(c.decision, threshold=0.7))
    if name == "laser":
        return LaserDetectorConfig(classifier=ClassifierConfig(n_estimators=7))
    from lsn.voxel.detector import VoxelDetectorConfig

    return VoxelDetectorConfig(threshold=0.7)


def _fitted(name: str):
    """The detector fitted on a few samples (the same sizes as its real training data, far fewer of them)."""
    rng = np.random.default_rng(0)
    if name == "rgbd":
        n = len(feature_names(SurfaceNormalConfig().features))
        x, y = rng.normal(size=(60, n)), np.tile([0, 1], 30)
        return SurfaceNormalDetector().fit_features(x, y)
    if name == "laser":
        cfg = LaserDetectorConfig(classifier=ClassifierConfig(n_estimators=5))
        x, y = rng.normal(size=(60, len(cfg.features.names))), np.tile([0, 1], 30)
        return LaserLegDetector(cfg).fit(x, y)
    from lsn.voxel.cnn import VoxelImageClassifier
    from lsn.voxel.detector import VoxelCnnDetector

    images = [rng.uniform(0, 1, (20 + k % 5, 12 + k % 3)) for k in range(8)]
    clf = VoxelImageClassifier.from_preset("native", epochs=1, threads=1)
    return VoxelCnnDetector(classifier=clf).fit(images, np.tile([0, 1], 4))


def _detect(det, name: str):
    if name == "rgbd":
        return det.detect(np.full((10, 3), 1.0), pose=np.eye(4))
    if name == "laser":
        return det.detect(LaserScan(np.ones(10), 0.0, 0.1))
    return det.detect([np.zeros((1, 3))], [np.eye(4)])


def _same_params(a: dict, b: dict) -> bool:
    """Parameters equal: configs by value, a sub-estimator (the voxel CNN) by its class and settings."""
    if set(a) != set(b):
        return False
    for k in a:
        x, y = a[k], b[k]
        if dataclasses.is_dataclass(x) or x is None or isinstance(x, (int, float, str)):
            if x != y:
                return False
        elif type(x) is not type(y) or {k: v for k, v in vars(x).items() if not k.endswith("_")} != {
            k: v for k, v in vars(y).items() if not k.endswith("_")
        }:
            return False
    return True


@pytest.mark.parametrize("name", DETECTORS)
def test_init_stores_its_keyword_arguments_and_nothing_else(name):
    cls = _cls(name)
    params = {"config": _other_config(name)} | ({"random_state": 3} if name == "laser" else {})
    det = cls(**params)
    assert vars(det) == det.get_params(deep=False) == {**cls().get_params(deep=False), **params}
    assert all(vars(det)[k] is v for k, v in params.items())  # stored as given, not copied or derived
    assert vars(cls()) == cls().get_params(deep=False)  # the defaults are stored values, not derived later
    # no public attribute of the class itself ends in "_" (a property there would look fitted)
    assert [n for n in dir(cls) if n.endswith("_") and not n.startswith("_")] == []
    assert [n for n, v in vars(cls).items() if isinstance(v, property)] == []


@pytest.mark.parametrize("name", DETECTORS)
def test_set_params_round_trip_and_unknown_parameters(name):
    cls = _cls(name)
    det = cls()
    other = _other_config(name)
    assert det.set_params(config=other) is det
    assert det.get_params()["config"] == other and det.config is other
    assert cls(**det.get_params(deep=False)).get_params(deep=False) == det.get_params(deep=False)
    with pytest.raises(ValueError, match="Invalid parameter 'threshold'"):
        det.set_params(threshold=0.5)


@pytest.mark.parametrize("name", DETECTORS)
def test_detect_before_fit_raises_not_fitted(name):
    det = _cls(name)()
    with pytest.raises(NotFittedError) as info:
        _detect(det, name)
    assert isinstance(info.value, LsnError)  # the CLI's clear error, not a traceback
    with pytest.raises(NotFittedError):
        check_is_fitted(det)
    assert not [k for k in vars(det) if k.endswith("_")]


@pytest.mark.parametrize("name", DETECTORS)
@pytest.mark.parametrize("how", ["fit", "load"])
def test_fitted_attributes_end_in_underscore_and_clone_is_unfitted(name, how):
    cls = _cls(name)
    det = _fitted(name) if how == "fit" else cls.default()
    params = set(det.get_params(deep=False))
    public = {k for k in vars(det) if not k.startswith("_")}
    assert public - params == FITTED[name]
    assert all(k.endswith("_") for k in public - params) and not any(k.endswith("_") for k in params)
    check_is_fitted(det)
    _detect(det, name)  # runs
    copy = clone(det)
    assert type(copy) is cls and copy is not det
    assert _same_params(copy.get_params(deep=False), det.get_params(deep=False))
    assert not [k for k in vars(copy) if k.endswith("_")]
    with pytest.raises(NotFittedError):
        _detect(copy, name)
    assert det.__sklearn_is_fitted__() and not copy.__sklearn_is_fitted__()
