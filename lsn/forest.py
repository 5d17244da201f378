"""Random forest person-vs-not classifier, with a safe file format and a numpy predictor.

Training uses scikit-learn's ``RandomForestClassifier``. The fitted trees are then exported
to plain arrays (:class:`TreeEnsemble`): every tree's ``feature``, ``threshold``,
``children_left/right`` and the person probability of its leaves, concatenated. Prediction
walks all (sample, tree) pairs at once, one numpy step per tree level, and equals
``predict_proba(X)[:, 1]`` of the sklearn forest (same float32 comparisons).

Files (:func:`save_model` / :func:`load_model`) are ``.npz`` archives read with
``allow_pickle=False``: only numeric arrays plus one ``metadata`` array holding UTF-8 JSON
(format, lsn version, config, feature layout, a SHA-256 of the arrays). Loading never runs
code; a file of another format or lsn version, with missing or mis-shaped arrays, or whose
arrays do not match their checksum is refused with :class:`~lsn.errors.ModelFileError`.
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lsn import __version__
from lsn.config import field
from lsn.errors import InputError, ModelFileError, NotFittedError

FORMAT = "lsn-tree-ensemble"
FORMAT_VERSION = 1
_ARRAYS = ("feature", "threshold", "left", "right", "value", "roots")


@dataclass(frozen=True)
class ForestConfig:
    """Random forest hyper-parameters."""

    n_estimators: int = field(60, description="trees in the forest")
    max_depth: int = field(14, description="deepest split of a tree (bounds model size and predict time)")
    min_samples_leaf: int = field(2, description="least training samples in a leaf")
    max_features: str = field("sqrt", description="features tried per split: 'sqrt', 'log2' or 'all'")
    balanced: bool = field(True, description="weight the classes inversely to their frequency")
    seed: int = field(0, description="random_state of the forest")


@dataclass(frozen=True)
class TreeEnsemble:
    """A forest as flat arrays; leaves point to themselves so that a walk can overrun.

    Attributes
    ----------
    feature : ndarray of shape (n_nodes,) int32
    threshold : ndarray of shape (n_nodes,) float64
        Go left when ``float32(x[feature]) <= threshold``; leaves have ``+inf``.
    left, right : ndarray of shape (n_nodes,) int32
        Global child indices (a leaf's are its own index).
    value : ndarray of shape (n_nodes,) float64
        Probability of "person" at each node (used at leaves).
    roots : ndarray of shape (n_trees,) int32
    depth : int
        Levels to walk (the deepest leaf's depth).
    n_features : int
    """

    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    value: np.ndarray
    roots: np.ndarray
    depth: int
    n_features: int

    @classmethod
    def from_sklearn(cls, forest: Any) -> TreeEnsemble:
        """Export a fitted binary ``RandomForestClassifier`` (class 1 = person)."""
        classes = list(forest.classes_)
        if classes not in ([0, 1], [1], [0]):
            raise InputError(f"forest must be binary with classes 0/1, got {classes}")
        pos = classes.index(1) if 1 in classes else None
        feats, thrs, lefts, rights, vals, roots = [], [], [], [], [], []
        offset, depth = 0, 0
        for est in forest.estimators_:
            t = est.tree_
            n = t.node_count
            leaf = t.children_left < 0
            ids = np.arange(n)
            lefts.append(np.where(leaf, ids, t.children_left) + offset)
            rights.append(np.where(leaf, ids, t.children_right) + offset)
            feats.append(np.where(leaf, 0, t.feature))
            thrs.append(np.where(leaf, np.inf, t.threshold))
            v = t.value[:, 0, :]
            tot = v.sum(axis=1)
            vals.append(v[:, pos] / np.where(tot > 0, tot, 1.0) if pos is not None else np.zeros(n))
            roots.append(offset)
            offset += n
            depth = max(depth, int(t.max_depth))
        return cls(
            feature=np.concatenate(feats).astype(np.int32),
            threshold=np.concatenate(thrs).astype(np.float64),
            left=np.concatenate(lefts).astype(np.int32),
            right=np.concatenate(rights).astype(np.int32),
            value=np.concatenate(vals).astype(np.float64),
            roots=np.asarray(roots, dtype=np.int32),
            depth=depth,
            n_features=int(forest.n_features_in_),
        )

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Person probability of each row of ``x`` (n_samples, n_features): mean over trees."""
        x = np.asarray(x)
        if x.ndim != 2 or x.shape[1] != self.n_features:
            raise InputError(f"forest expects (n, {self.n_features}) features, got {x.shape}")
        n = len(x)
        if n == 0:
            return np.zeros(0)
        flat = x.astype(np.float32).astype(np.float64).ravel()  # sklearn compares in float32
        n_trees = len(self.roots)
        node = np.tile(self.roots, n)  # (sample, tree) pairs, sample-major
        base = np.repeat(np.arange(n, dtype=np.int64) * self.n_features, n_trees)
        for _ in range(self.depth):
            go_left = flat[base + self.feature[node]] <= self.threshold[node]
            node = np.where(go_left, self.left[node], self.right[node])
        return self.value[node].reshape(n, n_trees).mean(axis=1)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays saved to a model file."""
        return {name: getattr(self, name) for name in _ARRAYS}


class ForestClassifier:
    """Person-vs-not random forest (scikit-learn for fitting, :class:`TreeEnsemble` for prediction).

    Parameters
    ----------
    config : ForestConfig
    """

    def __init__(self, config: ForestConfig = ForestConfig()) -> None:
        self.config = config

    def fit(self, x: np.ndarray, y: np.ndarray) -> ForestClassifier:
        """Fit on features ``x`` (n, n_features) and labels ``y`` (n,) in {0, 1}."""
        from sklearn.ensemble import RandomForestClassifier

        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y).astype(np.int64)
        if x.ndim != 2 or len(x) != len(y) or len(x) == 0:
            raise InputError(f"fit: need x of shape (n, f) and y of shape (n,), got {x.shape} and {y.shape}")
        if not np.isin(y, (0, 1)).all() or len(np.unique(y)) < 2:
            raise InputError("fit: labels must be 0 (not person) and 1 (person), both present")
        c = self.config
        rf = RandomForestClassifier(
            n_estimators=c.n_estimators,
            max_depth=c.max_depth,
            min_samples_leaf=c.min_samples_leaf,
            max_features=None if c.max_features == "all" else c.max_features,
            class_weight="balanced" if c.balanced else None,
            random_state=c.seed,
            n_jobs=1,
        )
        rf.fit(x, y)
        self.sklearn_ = rf
        self.ensemble_ = TreeEnsemble.from_sklearn(rf)
        return self

    @classmethod
    def from_ensemble(cls, ensemble: TreeEnsemble, config: ForestConfig = ForestConfig()) -> ForestClassifier:
        """A fitted classifier around exported (e.g. loaded) trees."""
        clf = cls(config)
        clf.ensemble_ = ensemble
        return clf

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Person probability of each row of ``x``; shape (n,)."""
        if "ensemble_" not in vars(self):
            raise NotFittedError("ForestClassifier: call fit (or load a model) first")
        return self.ensemble_.predict_proba(x)


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for name in _ARRAYS:
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_model(path: str | Path, ensemble: TreeEnsemble, metadata: dict[str, Any]) -> None:
    """Write ``ensemble`` and JSON-able ``metadata`` (config, feature layout, ...) to ``path`` (.npz)."""
    arrays = ensemble.arrays()
    meta = dict(metadata)
    meta.update(
        format=FORMAT,
        format_version=FORMAT_VERSION,
        lsn_version=__version__,
        depth=ensemble.depth,
        n_features=ensemble.n_features,
        sha256=_digest(arrays),
    )
    blob = np.frombuffer(json.dumps(meta, sort_keys=True).encode("utf-8"), dtype=np.uint8)
    path = Path(path)
    with open(path, "wb") as fh:  # exact name: np.savez would append ".npz"
        np.savez_compressed(fh, metadata=blob, **arrays)


def load_model(path: str | Path) -> tuple[TreeEnsemble, dict[str, Any]]:
    """Read a model file written by :func:`save_model`; never unpickles.

    Raises
    ------
    ModelFileError
        Not such a file, another format or lsn version, missing/mis-shaped arrays, checksum mismatch.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: no such model file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            if "metadata" not in npz.files:
                raise ModelFileError(f"{path}: not an lsn model (no metadata)")
            meta = json.loads(npz["metadata"].tobytes().decode("utf-8"))
            arrays = {name: npz[name] for name in _ARRAYS if name in npz.files}
    except ModelFileError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, UnicodeDecodeError, EOFError, KeyError) as exc:
        raise ModelFileError(f"{path}: unreadable or corrupt model file ({exc})") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an lsn tree-ensemble model")
    if meta.get("format_version") != FORMAT_VERSION:
        raise ModelFileError(f"{path}: model format version {meta.get('format_version')}, this lsn reads {FORMAT_VERSION}")
    if _minor(meta.get("lsn_version")) != _minor(__version__):
        raise ModelFileError(
            f"{path}: written by lsn {meta.get('lsn_version')}, this is lsn {__version__}; retrain with `lsn train rgbd`"
        )
    missing = [n for n in _ARRAYS if n not in arrays]
    if missing:
        raise ModelFileError(f"{path}: missing arrays {', '.join(missing)}")
    if meta.get("sha256") != _digest(arrays):
        raise ModelFileError(f"{path}: arrays do not match their checksum (corrupt or edited file)")
    try:
        ens = TreeEnsemble(
            feature=arrays["feature"].astype(np.int32),
            threshold=arrays["threshold"].astype(np.float64),
            left=arrays["left"].astype(np.int32),
            right=arrays["right"].astype(np.int32),
            value=arrays["value"].astype(np.float64),
            roots=arrays["roots"].astype(np.int32),
            depth=int(meta["depth"]),
            n_features=int(meta["n_features"]),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{path}: bad metadata ({exc})") from exc
    _check(ens, path)
    return ens, meta


def _minor(version: Any) -> tuple[str, ...]:
    return tuple(str(version).split(".")[:2])


def _check(ens: TreeEnsemble, path: Path) -> None:
    n = len(ens.feature)
    shapes_ok = all(len(a) == n and a.ndim == 1 for a in (ens.threshold, ens.left, ens.right, ens.value))
    if not shapes_ok or n == 0 or ens.roots.ndim != 1 or len(ens.roots) == 0:
        raise ModelFileError(f"{path}: node arrays of different lengths or empty")
    for name, a in (("left", ens.left), ("right", ens.right), ("roots", ens.roots)):
        if a.min() < 0 or a.max() >= n:
            raise ModelFileError(f"{path}: {name} indexes nodes that do not exist")
    if ens.feature.min() < 0 or ens.feature.max() >= ens.n_features or ens.depth < 0 or ens.depth > 1000:
        raise ModelFileError(f"{path}: features or depth out of range")
