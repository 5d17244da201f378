"""Forest: numpy predictor equals sklearn; safe files round trip; tampered or foreign files refused."""

import json
import zipfile

import numpy as np
import pytest

from lsn.errors import ModelFileError, NotFittedError
from lsn.rgbd.forest import ForestClassifier, ForestConfig, load_model, save_model
from lsn.trees import TreeEnsemble


def _data(n=400, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 6))
    y = (x[:, 0] + 0.5 * x[:, 1] ** 2 + 0.3 * rng.normal(size=n) > 0.4).astype(int)
    return x, y


def test_numpy_predictor_equals_sklearn_and_round_trips(tmp_path):
    x, y = _data()
    clf = ForestClassifier(ForestConfig(n_estimators=25, max_depth=10)).fit(x, y)
    xt, _ = _data(300, seed=1)
    ref = clf.sklearn_.predict_proba(xt)[:, 1]
    np.testing.assert_allclose(clf.predict_proba(xt), ref, atol=1e-12)
    path = tmp_path / "m.npz"
    save_model(path, clf.ensemble_, {"note": "test"})
    ens, meta = load_model(path)
    assert meta["note"] == "test" and meta["n_features"] == 6
    np.testing.assert_allclose(ens.predict_proba(xt), ref, atol=1e-12)
    # the plain numpy walk reaches the same leaves, also as the fallback of predict_proba
    np.testing.assert_allclose(ens.apply_numpy(xt).mean(axis=1), ref, atol=1e-12)
    fallback = TreeEnsemble.from_arrays(ens.arrays(), ens.n_features)
    object.__setattr__(fallback, "_compiled_trees", [])  # as if the compiled rebuild were unavailable
    np.testing.assert_allclose(fallback.predict_proba(xt), ref, atol=1e-12)


def test_single_tree_export_equals_sklearn():
    from sklearn.tree import DecisionTreeClassifier

    x, y = _data()
    xt, _ = _data(300, seed=2)
    dt = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=2, random_state=0).fit(x, y)
    ens = TreeEnsemble.from_sklearn(dt)
    assert ens.n_trees == 1
    np.testing.assert_allclose(ens.predict_proba(xt), dt.predict_proba(xt)[:, 1], atol=1e-12)


def test_the_older_layout_is_refused_with_a_retrain_hint(tmp_path):
    """lsn's first RGB-D models (one 'metadata' entry, one checksum) are no longer read."""
    old = tmp_path / "old.npz"
    meta = json.dumps({"format": "lsn-tree-ensemble", "format_version": 1, "n_features": 40}).encode()
    np.savez(old, metadata=np.frombuffer(meta, dtype=np.uint8), feature=np.zeros(3, dtype=np.int64))
    with pytest.raises(ModelFileError, match="older lsn layout.*lsn train rgbd"):
        load_model(old)

def test_not_fitted():
    with pytest.raises(NotFittedError):
        ForestClassifier().predict_proba(np.zeros((1, 3)))


def _rewrite(src, dst, edit):
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    edit(arrays)
    with open(dst, "wb") as fh:
        np.savez(fh, **arrays)


def test_tampered_other_version_and_corrupt_files_are_refused(tmp_path):
    x, y = _data()
    clf = ForestClassifier(ForestConfig(n_estimators=5, max_depth=5)).fit(x, y)
    good = tmp_path / "good.npz"
    save_model(good, clf.ensemble_, {})

    def bump_threshold(a):
        a["a_tree_threshold"] = a["a_tree_threshold"] + 0.1

    def other_version(a):
        meta = json.loads(a["meta_json"].tobytes())
        meta["lsn_version"] = "99.0.0"
        a["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)

    def other_format(a):
        meta = json.loads(a["meta_json"].tobytes())
        meta["format_version"] = 3
        a["meta_json"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)

    for edit, msg in [(bump_threshold, "checksum"), (other_version, "99.0.0"), (other_format, "format version")]:
        bad = tmp_path / f"{edit.__name__}.npz"
        _rewrite(good, bad, edit)
        with pytest.raises(ModelFileError, match=msg):
            load_model(bad)
    # a pickled object array inside is refused, not executed
    pick = tmp_path / "pickle.npz"
    with open(pick, "wb") as fh:
        np.savez(fh, meta_json=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ModelFileError):
        load_model(pick)
    # truncated file
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(good.read_bytes()[:200])
    with pytest.raises(ModelFileError):
        load_model(trunc)
    # not a zip at all / missing
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(ModelFileError):
        load_model(tmp_path / "text.npz")
    with pytest.raises(ModelFileError):
        load_model(tmp_path / "absent.npz")
    assert zipfile.is_zipfile(good)
