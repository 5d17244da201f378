"""Classifiers: separable synthetic data, the real bags split by bag, model files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lsn.errors import InputError, ModelFileError, NotFittedError
from lsn.laser.classifiers import (
    KINDS,
    ClassifierConfig,
    LegClassifier,
    load_model_file,
    save_model_file,
)
from lsn.trees import TreeEnsemble


def _blobs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    y = (rng.random(n) < 0.3).astype(int)
    X = rng.normal(0, 1, (n, 4)) + y[:, None] * np.array([2.5, -2.0, 0.0, 1.0])
    return X, y


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_learns_separable_data_and_round_trips(kind, tmp_path):
    X, y = _blobs(600, 0)
    Xt, yt = _blobs(400, 1)
    cfg = ClassifierConfig(kind=kind, n_estimators=20, mlp_max_iter=200)
    clf = LegClassifier(cfg, random_state=0).fit(X, y)
    acc = np.mean(clf.predict(Xt) == yt)
    assert acc > 0.9, (kind, acc)
    s = clf.decision_scores(Xt)
    assert s.shape == (400,) and np.all((s >= 0) & (s <= 1))
    path = save_model_file(tmp_path / f"{kind}.npz", clf.arrays_, {"kind": kind})
    arrays, meta = load_model_file(path)
    again = LegClassifier.from_arrays(cfg, arrays, 4)
    np.testing.assert_array_equal(again.decision_scores(Xt), s)
    assert meta["kind"] == kind and meta["format_version"] == 1


def test_scores_equal_sklearn_and_the_numpy_traversal():
    from sklearn.ensemble import AdaBoostClassifier, RandomForestClassifier
    from sklearn.tree import DecisionTreeClassifier

    X, y = _blobs(500, 2)
    Xt, _ = _blobs(300, 3)
    rf = LegClassifier(ClassifierConfig(n_estimators=15, min_samples_leaf=1, class_weight="none"), random_state=4).fit(X, y)
    ref = RandomForestClassifier(n_estimators=15, random_state=4, n_jobs=1).fit(X, y)
    np.testing.assert_allclose(rf.decision_scores(Xt), ref.predict_proba(Xt)[:, 1], atol=1e-12)
    np.testing.assert_allclose(TreeEnsemble.from_sklearn(ref).apply_numpy(Xt).mean(axis=1),
                               ref.predict_proba(Xt)[:, 1], atol=1e-12)
    ada = LegClassifier(ClassifierConfig(kind="adaboost"), random_state=0).fit(X, y)
    ref_a = AdaBoostClassifier(estimator=DecisionTreeClassifier(max_depth=1), n_estimators=50, random_state=0).fit(X, y)
    # our score is the weighted stump vote rescaled to [0, 1]: an increasing linear map of sklearn's
    ours, theirs = 2 * ada.decision_scores(Xt) - 1, ref_a.decision_function(Xt)
    scale = np.dot(ours, theirs) / np.dot(theirs, theirs)
    assert scale > 0
    np.testing.assert_allclose(ours, scale * theirs, atol=1e-9)
    np.testing.assert_array_equal(ada.predict(Xt), ref_a.predict(Xt))
    dt = LegClassifier(ClassifierConfig(kind="decision_tree"), random_state=0).fit(X, y)
    assert dt.arrays_["tree_start"].size == 2  # one tree, grown on entropy
    ref_t = DecisionTreeClassifier(criterion="entropy", min_samples_leaf=5, class_weight="balanced", random_state=0)
    ref_t.fit(X, y)
    np.testing.assert_allclose(dt.decision_scores(Xt), ref_t.predict_proba(Xt)[:, 1], atol=1e-12)


def test_misuse_is_refused():
    with pytest.raises(NotFittedError):
        LegClassifier().decision_scores(np.zeros((1, 3)))
    with pytest.raises(InputError, match="both classes"):
        LegClassifier().fit(np.zeros((5, 2)), np.zeros(5))
    with pytest.raises(InputError, match="NaN"):
        LegClassifier().fit(np.array([[np.nan, 1.0], [0, 1]]), np.array([0, 1]))
    with pytest.raises(InputError, match="kind"):
        ClassifierConfig(kind="svm")  # type: ignore[arg-type]
    X, y = _blobs(100, 0)
    clf = LegClassifier(ClassifierConfig(n_estimators=3)).fit(X, y)
    with pytest.raises(InputError, match="shape"):
        clf.decision_scores(np.zeros((2, 5)))
    assert clf.decision_scores(np.zeros((0, 4))).shape == (0,)


def test_tampered_or_foreign_files_are_refused(tmp_path):
    X, y = _blobs(200, 0)
    clf = LegClassifier(ClassifierConfig(n_estimators=3)).fit(X, y)
    path = save_model_file(tmp_path / "m.npz", clf.arrays_, {"kind": "random_forest"})
    # change one threshold and write the archive again with the old metadata
    with np.load(path, allow_pickle=False) as z:
        contents = {k: z[k] for k in z.files}
    contents["a_tree_threshold"] = contents["a_tree_threshold"] + 0.5
    bad = tmp_path / "tampered.npz"
    np.savez(bad, **contents)
    with pytest.raises(ModelFileError, match="SHA-256"):
        load_model_file(bad)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(ModelFileError, match="not a readable"):
        load_model_file(junk)
    np.savez(tmp_path / "plain.npz", x=np.zeros(3))
    with pytest.raises(ModelFileError, match="metadata"):
        load_model_file(tmp_path / "plain.npz")
    with pytest.raises(ModelFileError, match="no such"):
        load_model_file(tmp_path / "missing.npz")
    # another lsn version, or the RGB-D detector's format, is refused
    with np.load(path, allow_pickle=False) as z:
        contents = {k: z[k] for k in z.files}
    meta = json.loads(contents["meta_json"].tobytes())
    for key, value, msg in [("lsn_version", "99.0.0", "99.0.0"), ("format", "lsn-tree-ensemble", "format")]:
        edited = dict(meta, **{key: value})
        contents["meta_json"] = np.frombuffer(json.dumps(edited).encode(), dtype=np.uint8)
        np.savez(tmp_path / "edited.npz", **contents)
        with pytest.raises(ModelFileError, match=msg):
            load_model_file(tmp_path / "edited.npz")
    # arrays that are consistent with their checksum but not a valid tree
    arrays = dict(clf.arrays_)
    arrays["tree_left"] = arrays["tree_left"].copy()
    arrays["tree_left"][0] = 0
    with pytest.raises(ModelFileError, match="children"):
        LegClassifier.from_arrays(ClassifierConfig(), arrays, 4)
