"""Model files of the three detectors, edited by someone who also recomputes the checksums.

Tree arrays (leaf values, children, features, offsets, dtypes, shapes), metadata (types,
versions, configs, nesting, size) and the voxel CNN's description and tensors. Loading gives a
ModelFileError or a model whose scores are probabilities in [0, 1]; never a traceback, never
code run, never an allocation above 1 GiB.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from fuzz_support import clean
from hypothesis import given
from hypothesis import strategies as st

import lsn
from lsn.errors import ModelFileError
from lsn.model_file import array_digests, load_arrays

MODELS = Path(lsn.__file__).resolve().parent / "models"
LASER_MODEL = MODELS / "laser_default.npz"
VOXEL_MODEL = str(MODELS / "voxel_default")


def write_model(path, arrays: dict[str, np.ndarray], meta: dict | bytes, *, checksums: bool = True) -> None:
    """An lsn model file as an attacker writes it: any arrays and metadata, checksums recomputed."""
    if isinstance(meta, dict):
        meta = dict(meta)
        if checksums:
            meta["sha256"] = array_digests(arrays)
        meta = json.dumps(meta).encode()
    payload = {"a_" + k: v for k, v in arrays.items()}
    payload["meta_json"] = np.frombuffer(meta, dtype=np.uint8)
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **payload)


@pytest.fixture(scope="module")
def rgbd_model(tmp_path_factory):
    """A small fitted RGB-D forest (3 trees of depth 4) as (arrays, metadata)."""
    from lsn.rgbd.detector import DEFAULT_CONFIG, SurfaceNormalDetector
    from lsn.rgbd.features import feature_names
    from lsn.rgbd.forest import FORMAT, FORMAT_VERSION, ForestConfig

    cfg = dataclasses.replace(DEFAULT_CONFIG, forest=ForestConfig(n_estimators=3, max_depth=4))
    n = len(feature_names(cfg.features))
    rng = np.random.default_rng(0)
    det = SurfaceNormalDetector(cfg).fit_features(rng.normal(size=(200, n)), rng.integers(0, 2, 200))
    path = tmp_path_factory.mktemp("rgbd") / "m.npz"
    det.save(path)
    arrays, meta = load_arrays(path, FORMAT, FORMAT_VERSION)
    return arrays, meta, n


@pytest.fixture(scope="module")
def laser_model():
    from lsn.laser.classifiers import FORMAT, FORMAT_VERSION

    arrays, meta = load_arrays(LASER_MODEL, FORMAT, FORMAT_VERSION)
    return arrays, meta


TREE_KEYS = ("tree_left", "tree_right", "tree_feature", "tree_threshold", "tree_value", "tree_start")


@st.composite
def tree_edits(draw, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    out = {k: v.copy() for k, v in arrays.items()}
    for _ in range(draw(st.integers(1, 3))):
        key = draw(st.sampled_from(TREE_KEYS))
        a = out[key]
        how = draw(st.sampled_from(["value", "value", "dtype", "shape", "drop"]))
        if how == "value" and a.size:
            i = draw(st.integers(0, a.size - 1))
            if a.dtype.kind == "f":
                a[i] = draw(st.sampled_from([7.0, -1.0, 1.0 + 1e-9, np.nan, np.inf, -np.inf, 0.5, 1e308]))
            else:
                a[i] = draw(st.sampled_from([-1, -2, 0, 1, a.size, a.size + 5, 2**62, i, i - 1]))
        elif how == "dtype":
            out[key] = a.astype(draw(st.sampled_from([np.float32, np.int32, np.uint64, np.int8, np.bool_, np.complex128])))
        elif how == "shape":
            out[key] = a.reshape(-1, 1) if draw(st.booleans()) else a[: max(0, a.size - draw(st.integers(1, 3)))]
        else:
            del out[key]
    return out


@st.composite
def meta_edits(draw, meta: dict) -> dict | bytes:
    m = json.loads(json.dumps(meta))
    key = draw(st.sampled_from(["n_features", "feature_names", "config", "training", "detector", "lsn_version",
                                "format_version", "format", "nesting", "size", "n_trees"]))
    if key == "nesting":
        depth = draw(st.sampled_from([70, 5000, 200_000]))
        return b'{"format": ' + json.dumps(m["format"]).encode() + b', "x": ' + b"[" * depth + b"]" * depth + b"}"
    if key == "size":
        return json.dumps({**m, "training": {"blob": "x" * (17 << 20)}}).encode()
    if key == "config" and isinstance(m.get("config"), dict):
        section = draw(st.sampled_from(sorted(m["config"])))
        value = draw(st.sampled_from([-1e6, 1e6, 0, -1, 1e-300, 10**30, "x", None, [], {"bogus": 1}, True]))
        if isinstance(m["config"][section], dict) and m["config"][section]:
            field = draw(st.sampled_from(sorted(m["config"][section])))
            m["config"][section][field] = value
        else:
            m["config"][section] = value
        return m
    m[key] = draw(st.sampled_from([None, "x", -1, 0, 10**30, 1.5, [], {}, ["a"], "0.9.0", 2, True, "lsn-tree-ensemble"]))
    return m


def _scores_are_probabilities(clf_scores) -> None:
    s = np.asarray(clf_scores)
    assert np.all(np.isfinite(s)) and np.all((s >= 0) & (s <= 1)), f"scores outside [0, 1]: {s[:5]}"


@given(st.data())
def test_rgbd_model_edits(tmp_path_factory, rgbd_model, data):
    from lsn.rgbd.detector import SurfaceNormalDetector

    arrays, meta, n = rgbd_model
    if data.draw(st.booleans()):
        arrays = data.draw(tree_edits(arrays))
    else:
        meta = data.draw(meta_edits(meta))
    path = tmp_path_factory.mktemp("rgbd-edit") / "m.npz"
    write_model(path, arrays, meta)
    det, _ = clean(SurfaceNormalDetector.load, path)
    if det is not None:
        x = np.random.default_rng(1).normal(size=(64, n)) * 3
        _scores_are_probabilities(det.classifier_.predict_proba(x))


@given(st.data())
def test_laser_model_edits(tmp_path_factory, laser_model, data):
    from lsn.laser.detector import LaserLegDetector

    arrays, meta = laser_model
    if data.draw(st.booleans()):
        arrays = data.draw(tree_edits(arrays))
    else:
        meta = data.draw(meta_edits(meta))
    path = tmp_path_factory.mktemp("laser-edit") / "m.npz"
    write_model(path, arrays, meta)
    det, _ = clean(LaserLegDetector.load, path)
    if det is not None:
        x = np.random.default_rng(1).normal(size=(64, det.classifier_.n_features_)) * 3
        _scores_are_probabilities(det.classifier_.decision_scores(x))


def test_a_forest_with_edited_leaves_and_recomputed_checksums_is_refused(tmp_path, rgbd_model, laser_model):
    from lsn.laser.detector import LaserLegDetector
    from lsn.rgbd.detector import SurfaceNormalDetector

    for (arrays, meta, *_), cls in ((rgbd_model, SurfaceNormalDetector), (laser_model, LaserLegDetector)):
        edited = dict(arrays, tree_value=np.where(arrays["tree_left"] < 0, 7.0, arrays["tree_value"]))
        path = tmp_path / f"{cls.__name__}.npz"
        write_model(path, edited, meta)
        with pytest.raises(ModelFileError, match=r"probabilities in \[0, 1\]"):
            cls.load(path)


@pytest.mark.parametrize("depth", [100, 100_000])
def test_deeply_nested_or_huge_metadata_is_refused(tmp_path, rgbd_model, depth):
    from lsn.rgbd.detector import SurfaceNormalDetector

    arrays, meta, _ = rgbd_model
    path = tmp_path / "deep.npz"
    write_model(path, arrays, b'{"format": "lsn-tree-ensemble", "x": ' + b"[" * depth + b"]" * depth + b"}")
    with pytest.raises(ModelFileError, match="nested too deeply"):
        SurfaceNormalDetector.load(path)
    path = tmp_path / "big.npz"
    write_model(path, arrays, json.dumps({**meta, "blob": "x" * (20 << 20)}).encode())
    with pytest.raises(ModelFileError, match="more than its bound"):
        SurfaceNormalDetector.load(path)


def test_a_truncated_model_file_is_a_model_file_error(tmp_path):
    from lsn.laser.detector import LaserLegDetector
    from lsn.voxel.cnn import VoxelImageClassifier

    raw = open(LASER_MODEL, "rb").read()
    for cut in (0, 10, len(raw) // 2, len(raw) - 1):
        (tmp_path / "cut.npz").write_bytes(raw[:cut])
        with pytest.raises(ModelFileError):
            LaserLegDetector.load(tmp_path / "cut.npz")
    pytest.importorskip("torch")
    shutil.copy(VOXEL_MODEL + ".json", tmp_path / "v.json")
    raw = open(VOXEL_MODEL + ".npz", "rb").read()
    (tmp_path / "v.npz").write_bytes(raw[: len(raw) // 2])
    meta = json.loads((tmp_path / "v.json").read_text())
    meta["sha256"] = hashlib.sha256((tmp_path / "v.npz").read_bytes()).hexdigest()  # the attacker fixes the checksum
    (tmp_path / "v.json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match="not a readable"):
        VoxelImageClassifier.load(tmp_path / "v.npz")


# ------------------------------------------------------------------ voxel CNN (.npz of tensors + .json)


@pytest.fixture(scope="module")
def voxel_model():
    pytest.importorskip("torch")
    meta = json.loads(open(VOXEL_MODEL + ".json", encoding="utf-8").read())
    tensors = dict(np.load(VOXEL_MODEL + ".npz"))
    return meta, tensors


def _write_voxel(folder, meta: dict | str, tensors: dict[str, np.ndarray], *, fix_checksum: bool = True):
    npz = folder / "v.npz"
    buf = io.BytesIO()
    np.savez(buf, **tensors)
    npz.write_bytes(buf.getvalue())
    if isinstance(meta, dict) and fix_checksum:
        meta = dict(meta, sha256=hashlib.sha256(npz.read_bytes()).hexdigest())
    (folder / "v.json").write_text(meta if isinstance(meta, str) else json.dumps(meta), encoding="utf-8")
    return npz


@given(st.data())
def test_voxel_model_edits(tmp_path_factory, voxel_model, data):
    from lsn.voxel.cnn import VoxelImageClassifier

    meta, tensors = voxel_model
    meta = json.loads(json.dumps(meta))
    tensors = {k: v.copy() for k, v in tensors.items()}
    what = data.draw(st.sampled_from(["cnn", "version", "tensor", "json", "nesting"]))
    if what == "cnn":
        field = data.draw(st.sampled_from(["widths", "input_size", "channels", "resize", "pool_last"]))
        meta["cnn"][field] = data.draw(st.sampled_from([[100_000], [16, 32, 64] * 20, [0], 10**6, 1, 3, -5, "x", None,
                                                        [2**40], True]))
    elif what == "version":
        key = data.draw(st.sampled_from(["lsn_version", "format_version", "format", "class_names"]))
        meta[key] = data.draw(st.sampled_from(["0.2.0", "1.0", 2, 0, None, "lsn-voxel", ["Human", "NotHuman"]]))
    elif what == "tensor":
        key = data.draw(st.sampled_from(sorted(tensors)))
        how = data.draw(st.sampled_from(["nan", "shape", "dtype", "drop"]))
        if how == "nan" and tensors[key].dtype.kind == "f":
            tensors[key] = np.full_like(tensors[key], np.nan)
        elif how == "shape":
            tensors[key] = tensors[key].reshape(-1)[:-1] if tensors[key].size > 1 else np.zeros((2, 2))
        elif how == "dtype":
            tensors[key] = tensors[key].astype(data.draw(st.sampled_from([np.int8, np.complex64, "U2", np.bool_])))
        else:
            del tensors[key]
    elif what == "nesting":
        d = data.draw(st.sampled_from([80, 100_000]))
        meta = '{"format": "x", "a": ' + "[" * d + "]" * d + "}"
    else:
        meta = data.draw(st.sampled_from(["", "[]", "{", "null", '"x"', "\x00"]))
    folder = tmp_path_factory.mktemp("vox")
    npz = _write_voxel(folder, meta, tensors)
    clf, _ = clean(VoxelImageClassifier.load, npz)
    if clf is not None:
        _scores_are_probabilities(clf.predict_proba([np.random.default_rng(0).uniform(size=(20, 12))]))


def test_a_voxel_model_of_another_lsn_version_or_huge_layers_is_refused(tmp_path, voxel_model):
    from lsn.voxel.cnn import VoxelImageClassifier

    meta, tensors = voxel_model
    _write_voxel(tmp_path, dict(meta, lsn_version="0.2.0"), tensors)
    with pytest.raises(ModelFileError, match="written by lsn 0.2.0"):
        VoxelImageClassifier.load(tmp_path / "v.npz")
    _write_voxel(tmp_path, dict(meta, cnn=dict(meta["cnn"], widths=[4096, 4096, 4096], input_size=1024)), tensors)
    with pytest.raises(ModelFileError, match="bad configuration"):
        VoxelImageClassifier.load(tmp_path / "v.npz")
