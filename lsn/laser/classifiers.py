"""Leg / background classifiers of laser clusters, and their code-free model files.

Four kinds (:class:`ClassifierConfig` ``kind``):

* ``"random_forest"`` -- the paper's choice (Weka RandomForest; here scikit-learn's);
* ``"decision_tree"`` -- a C4.5-like tree (Weka J48): information-gain (entropy) splits;
* ``"mlp"`` -- a multilayer perceptron on standardised features;
* ``"adaboost"`` -- discrete AdaBoost of decision stumps (50 in Arras et al. 2007 and
  Spinello and Siegwart 2008, the baseline the paper compares against).

Fitting uses scikit-learn. Every fitted classifier is then exported to plain arrays
(tree nodes, stump thresholds, MLP weights) and predicts from those arrays only, so
that a classifier loaded from a file behaves exactly like the one that was saved.
Forest and tree are exported and evaluated by :class:`lsn.trees.TreeEnsemble`, the tree
export and predictor shared with the RGB-D detector (equal to scikit-learn's
``predict_proba``).

The files (:func:`save_model_file` / :func:`load_model_file`) use the one safe format of
:mod:`lsn.model_file`: an ``.npz`` of arrays (read with ``allow_pickle=False``) holding a
JSON metadata string with the SHA-256 of every array, so a truncated, edited, foreign or
other-version file is refused with :class:`ModelFileError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError, ModelFileError, NotFittedError
from lsn.model_file import load_arrays, save_arrays
from lsn.trees import TreeEnsemble

KINDS = ("random_forest", "decision_tree", "mlp", "adaboost")
FORMAT = "lsn.laser.model"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class ClassifierConfig:
    """Which classifier labels clusters, and its hyper-parameters."""

    kind: Literal["random_forest", "decision_tree", "mlp", "adaboost"] = field(
        "random_forest", description="'random_forest', 'decision_tree' (C4.5-like), 'mlp' or 'adaboost' (stumps)"
    )
    n_estimators: int = field(50, description="trees of the random forest")
    max_depth: int = field(0, description="depth limit of forest and tree (0: unlimited)")
    min_samples_leaf: int = field(5, description="fewest training samples in a leaf (forest and tree)")
    max_features: str = field("sqrt", description="features tried per split of the forest: 'sqrt', 'log2' or 'all'")
    class_weight: Literal["none", "balanced"] = field(
        "balanced", description="'balanced' reweights the classes inversely to their frequency (forest, tree)"
    )
    adaboost_stumps: int = field(50, description="decision stumps of AdaBoost")
    mlp_hidden: tuple[int, ...] = field((32, 16), description="hidden layer sizes of the MLP")
    mlp_max_iter: int = field(400, description="training epochs of the MLP (adam)")
    threshold: float = field(0.5, description="score at or above which a cluster is a leg (scores lie in [0, 1])")

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"ClassifierConfig.kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        for name in ("n_estimators", "adaboost_stumps", "mlp_max_iter", "min_samples_leaf"):
            if getattr(self, name) < 1:
                raise InputError(f"ClassifierConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.max_depth < 0:
            raise InputError(f"ClassifierConfig.max_depth must be >= 0, got {self.max_depth}")
        if self.max_features not in ("sqrt", "log2", "all"):
            raise InputError(f"ClassifierConfig.max_features must be 'sqrt', 'log2' or 'all', got {self.max_features!r}")
        if self.class_weight not in ("none", "balanced"):
            raise InputError(f"ClassifierConfig.class_weight must be 'none' or 'balanced', got {self.class_weight!r}")
        if not 0.0 <= self.threshold <= 1.0:
            raise InputError(f"ClassifierConfig.threshold must lie in [0, 1], got {self.threshold}")


# ---------------------------------------------------------------------------------------------
# The classifier
# ---------------------------------------------------------------------------------------------


class LegClassifier:
    """A binary leg / background classifier of cluster feature vectors.

    Parameters
    ----------
    config : ClassifierConfig
    random_state : int
        Seed of the forest's bootstraps, the MLP's initialisation and AdaBoost's stumps.

    Attributes
    ----------
    arrays_ : dict of str to ndarray
        The fitted model as plain arrays (what a model file stores).
    n_features_ : int
    """

    def __init__(self, config: ClassifierConfig | None = None, random_state: int = 0) -> None:
        self.config = config
        self.random_state = random_state

    @property
    def _cfg(self) -> ClassifierConfig:
        return self.config if self.config is not None else ClassifierConfig()

    def _check_fitted(self) -> None:
        if "arrays_" not in self.__dict__:
            raise NotFittedError("LegClassifier is not fitted: call fit() or load a model first")

    def fit(self, X: np.ndarray, y: np.ndarray, sample_weight: np.ndarray | None = None) -> LegClassifier:
        """Fit on features ``X`` (n_samples, n_features) and labels ``y`` (n_samples,), 1 = leg, 0 = background.

        ``sample_weight`` (n_samples,), optional, weighs the samples (forest, tree and AdaBoost; the MLP
        ignores it), on top of ``class_weight``.
        """
        X = np.asarray(X, dtype=np.float64)
        y = np.asarray(y).astype(np.int64)
        if X.ndim != 2 or y.shape != (X.shape[0],):
            raise InputError(f"fit needs X of shape (n, d) and y of shape (n,), got {X.shape} and {y.shape}")
        if sample_weight is not None:
            sample_weight = np.asarray(sample_weight, dtype=np.float64)
            if sample_weight.shape != y.shape or not np.all(np.isfinite(sample_weight)) or np.any(sample_weight < 0):
                raise InputError(f"fit: sample_weight must be {y.shape[0]} finite weights >= 0")
        if X.shape[0] == 0:
            raise InputError("fit needs at least one sample")
        if not np.all(np.isfinite(X)):
            raise InputError("fit: X contains NaN or inf")
        if not np.all((y == 0) | (y == 1)):
            raise InputError("fit: labels must be 0 (background) or 1 (leg)")
        if np.unique(y).size < 2:
            raise InputError("fit needs samples of both classes (legs and background)")
        cfg = self._cfg
        rs = self.random_state
        depth = cfg.max_depth if cfg.max_depth > 0 else None
        cw = "balanced" if cfg.class_weight == "balanced" else None
        arrays: dict[str, np.ndarray]
        if cfg.kind == "random_forest":
            from sklearn.ensemble import RandomForestClassifier

            mf = None if cfg.max_features == "all" else cfg.max_features
            est = RandomForestClassifier(
                n_estimators=cfg.n_estimators, max_depth=depth, min_samples_leaf=cfg.min_samples_leaf,
                max_features=mf, class_weight=cw, random_state=rs, n_jobs=1,
            ).fit(X, y, sample_weight=sample_weight)
            arrays = TreeEnsemble.from_sklearn(est).arrays()
        elif cfg.kind == "decision_tree":
            from sklearn.tree import DecisionTreeClassifier

            est = DecisionTreeClassifier(
                criterion="entropy", max_depth=depth, min_samples_leaf=max(cfg.min_samples_leaf, 2),
                class_weight=cw, random_state=rs,
            ).fit(X, y, sample_weight=sample_weight)
            arrays = TreeEnsemble.from_sklearn(est).arrays()
        elif cfg.kind == "adaboost":
            from sklearn.ensemble import AdaBoostClassifier
            from sklearn.tree import DecisionTreeClassifier

            est = AdaBoostClassifier(
                estimator=DecisionTreeClassifier(max_depth=1), n_estimators=cfg.adaboost_stumps, random_state=rs
            ).fit(X, y, sample_weight=sample_weight)
            feats, thrs, lo, hi = [], [], [], []
            for stump in est.estimators_:
                t = stump.tree_
                cls = stump.classes_
                if t.node_count == 1:  # a constant stump
                    c = cls[int(np.argmax(t.value[0, 0]))]
                    feats.append(0)
                    thrs.append(np.inf)
                    lo.append(1.0 if c == 1 else -1.0)
                    hi.append(1.0 if c == 1 else -1.0)
                    continue
                lc, rc = t.children_left[0], t.children_right[0]
                feats.append(int(t.feature[0]))
                thrs.append(float(t.threshold[0]))
                lo.append(1.0 if cls[int(np.argmax(t.value[lc, 0]))] == 1 else -1.0)
                hi.append(1.0 if cls[int(np.argmax(t.value[rc, 0]))] == 1 else -1.0)
            w = np.asarray(est.estimator_weights_[: len(feats)], dtype=np.float64)
            arrays = {
                "stump_feature": np.asarray(feats, dtype=np.int64),
                "stump_threshold": np.asarray(thrs, dtype=np.float64),
                "stump_left": np.asarray(lo),
                "stump_right": np.asarray(hi),
                "stump_weight": w,
            }
        else:  # mlp
            from sklearn.neural_network import MLPClassifier

            mean = X.mean(axis=0)
            scale = X.std(axis=0)
            scale = np.where(scale > 0, scale, 1.0)
            est = MLPClassifier(
                hidden_layer_sizes=tuple(cfg.mlp_hidden), max_iter=cfg.mlp_max_iter, random_state=rs,
                early_stopping=False,
            ).fit((X - mean) / scale, y)
            arrays = {"mlp_mean": mean, "mlp_scale": scale, "mlp_layers": np.asarray(len(est.coefs_))}
            for i, (wt, b) in enumerate(zip(est.coefs_, est.intercepts_)):
                arrays[f"mlp_w{i}"] = np.asarray(wt, dtype=np.float64)
                arrays[f"mlp_b{i}"] = np.asarray(b, dtype=np.float64)
        self.arrays_ = arrays
        self.n_features_ = int(X.shape[1])
        self._build()
        return self

    def _build(self) -> None:
        """Prepare the fast evaluators from ``arrays_``."""
        kind = self._cfg.kind
        if kind in ("random_forest", "decision_tree"):
            self._trees = TreeEnsemble.from_arrays(self.arrays_, self.n_features_)

    def decision_scores(self, X: np.ndarray) -> np.ndarray:
        """Leg score of every sample, in [0, 1] (forest/tree: leaf vote fraction; AdaBoost: weighted vote rescaled).

        Parameters
        ----------
        X : ndarray of shape (n_samples, n_features)

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        self._check_fitted()
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features_:
            raise InputError(f"expected features of shape (n, {self.n_features_}), got {X.shape}")
        if X.shape[0] == 0:
            return np.zeros(0)
        a = self.arrays_
        kind = self._cfg.kind
        if kind in ("random_forest", "decision_tree"):
            return self._trees.predict_proba(X)
        if kind == "adaboost":
            x32 = X.astype(np.float32).astype(np.float64)  # the same rounding as scikit-learn's trees
            go_left = x32[:, a["stump_feature"]] <= a["stump_threshold"][None, :]
            h = np.where(go_left, a["stump_left"][None, :], a["stump_right"][None, :])
            w = a["stump_weight"]
            s = h @ w / max(float(w.sum()), 1e-12)
            return 0.5 * (s + 1.0)
        z = (X - a["mlp_mean"]) / a["mlp_scale"]
        n_layers = int(a["mlp_layers"])
        for i in range(n_layers):
            z = z @ a[f"mlp_w{i}"] + a[f"mlp_b{i}"]
            if i < n_layers - 1:
                z = np.maximum(z, 0.0)
        return 1.0 / (1.0 + np.exp(-np.clip(z[:, 0], -500, 500)))

    def predict(self, X: np.ndarray) -> np.ndarray:
        """1 (leg) where the score reaches ``config.threshold``, else 0; shape (n_samples,)."""
        return (self.decision_scores(X) >= self._cfg.threshold).astype(np.int64)

    @classmethod
    def from_arrays(
        cls, config: ClassifierConfig, arrays: dict[str, np.ndarray], n_features: int
    ) -> LegClassifier:
        """A fitted classifier from exported arrays (as read from a model file); validates them."""
        clf = cls(config)
        arrays = dict(arrays)
        kind = config.kind
        trees: TreeEnsemble | None = None
        try:
            if kind in ("random_forest", "decision_tree"):
                trees = TreeEnsemble.from_arrays(arrays, n_features)  # validates
            elif kind == "adaboost":
                m = arrays["stump_feature"].size
                for key in ("stump_threshold", "stump_left", "stump_right", "stump_weight"):
                    if arrays[key].shape != (m,):
                        raise ModelFileError(f"adaboost arrays: {key} has the wrong shape")
                if m == 0 or np.any(arrays["stump_feature"] < 0) or np.any(arrays["stump_feature"] >= n_features):
                    raise ModelFileError("adaboost arrays: a stump uses a feature that does not exist")
                if arrays["stump_feature"].dtype.kind not in "iu":
                    raise ModelFileError("adaboost arrays: stump_feature must hold integers")
                votes = np.concatenate([arrays["stump_left"], arrays["stump_right"]])
                weights = arrays["stump_weight"]
                if (not np.all(np.abs(votes) <= 1.0) or not np.all(np.isfinite(weights)) or np.any(weights < 0)
                        or np.any(np.isnan(arrays["stump_threshold"]))):
                    raise ModelFileError("adaboost arrays: votes must lie in [-1, 1], weights be finite and >= 0, thresholds numbers")
            else:
                if arrays["mlp_layers"].size != 1:
                    raise ModelFileError("mlp arrays: mlp_layers must be one number")
                n_layers = int(arrays["mlp_layers"].reshape(-1)[0])
                if not 1 <= n_layers <= 64:
                    raise ModelFileError(f"mlp arrays: {n_layers} layers")
                mlp = [arrays["mlp_mean"], arrays["mlp_scale"]] + [arrays[f"mlp_{w}{i}"] for i in range(n_layers) for w in "wb"]
                if not all(np.all(np.isfinite(a)) for a in mlp) or np.any(arrays["mlp_scale"] == 0):
                    raise ModelFileError("mlp arrays: weights must be finite and the scales non-zero")
                width = n_features
                if arrays["mlp_mean"].shape != (n_features,) or arrays["mlp_scale"].shape != (n_features,):
                    raise ModelFileError("mlp arrays: the scaler does not match the feature count")
                for i in range(n_layers):
                    w, b = arrays[f"mlp_w{i}"], arrays[f"mlp_b{i}"]
                    if w.ndim != 2 or w.shape[0] != width or b.shape != (w.shape[1],):
                        raise ModelFileError(f"mlp arrays: layer {i} has shape {w.shape} after width {width}")
                    width = w.shape[1]
                if width != 1:
                    raise ModelFileError("mlp arrays: the last layer must have one output")
        except KeyError as exc:
            raise ModelFileError(f"{kind} model lacks the array {exc}") from exc
        except (TypeError, ValueError, OverflowError) as exc:  # arrays of the wrong kind (ModelFileError is a ValueError)
            if isinstance(exc, ModelFileError):
                raise
            raise ModelFileError(f"{kind} model arrays are malformed ({exc})") from exc
        clf.arrays_ = arrays
        clf.n_features_ = int(n_features)
        if trees is None:
            clf._build()
        else:
            clf._trees = trees
        return clf


# ---------------------------------------------------------------------------------------------
# Model files
# ---------------------------------------------------------------------------------------------


def save_model_file(path: str | Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Path:
    """Write ``arrays`` and JSON ``meta`` to one ``.npz`` (:func:`lsn.model_file.save_arrays`).

    Returns the path written (``.npz`` is appended when missing).
    """
    return save_arrays(path, arrays, meta, FORMAT, FORMAT_VERSION)


def load_model_file(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a model file written by :func:`save_model_file`; refuse anything else.

    Raises
    ------
    ModelFileError
        Missing, not an npz, without metadata, of another format, format version or lsn
        version, or whose arrays do not match the recorded SHA-256 (tampered or corrupt).
    """
    return load_arrays(path, FORMAT, FORMAT_VERSION, retrain_hint="retrain with `lsn train laser`")
