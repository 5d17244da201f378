"""Random forest person-vs-not classifier of the RGB-D detector, and its model files.

Training uses scikit-learn's ``RandomForestClassifier``; the fitted trees are exported to a
:class:`~lsn.trees.TreeEnsemble` (the one tree export and predictor of lsn, shared with the
laser detector), whose ``predict_proba`` equals the sklearn forest's ``predict_proba(X)[:, 1]``.

Files (:func:`save_model` / :func:`load_model`) use the one safe format of
:mod:`lsn.model_file` (npz read with ``allow_pickle=False``, JSON metadata, SHA-256 of every
array, and the one version rule of :func:`lsn.model_file.check_version`). Files of the older
RGB-D layout (format version 1) are refused, with the command that retrains the model.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lsn.config import field
from lsn.errors import InputError, ModelFileError, NotFittedError
from lsn.model_file import load_arrays, save_arrays
from lsn.trees import TreeEnsemble

FORMAT = "lsn-tree-ensemble"
FORMAT_VERSION = 2
_RETRAIN = "retrain with `lsn train rgbd`"


@dataclass(frozen=True)
class ForestConfig:
    """Random forest hyper-parameters."""

    n_estimators: int = field(60, description="trees in the forest")
    max_depth: int = field(14, description="deepest split of a tree (bounds model size and predict time)")
    min_samples_leaf: int = field(2, description="least training samples in a leaf")
    max_features: str = field("sqrt", description="features tried per split: 'sqrt', 'log2' or 'all'")
    balanced: bool = field(True, description="weight the classes inversely to their frequency")
    seed: int = field(0, description="random_state of the forest")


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


def save_model(path: str | Path, ensemble: TreeEnsemble, metadata: dict[str, Any]) -> None:
    """Write ``ensemble`` and JSON-able ``metadata`` (config, feature layout, ...) to exactly ``path``."""
    meta = dict(metadata)
    meta.update(n_features=ensemble.n_features, n_trees=ensemble.n_trees)
    save_arrays(path, ensemble.arrays(), meta, FORMAT, FORMAT_VERSION, add_suffix=False)


def load_model(path: str | Path) -> tuple[TreeEnsemble, dict[str, Any]]:
    """Read a model file written by :func:`save_model`; never unpickles.

    Raises
    ------
    ModelFileError
        Not such a file, another format or lsn version, missing/mis-shaped arrays, checksum mismatch.
    """
    arrays, meta = load_arrays(path, FORMAT, FORMAT_VERSION, retrain_hint=_RETRAIN)
    try:
        n_features = int(meta["n_features"])
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise ModelFileError(f"{path}: bad metadata ({exc})") from exc
    try:
        ens = TreeEnsemble.from_arrays(arrays, n_features)
    except ModelFileError as exc:
        raise ModelFileError(f"{path}: {exc}") from exc
    return ens, meta


__all__ = ["FORMAT", "FORMAT_VERSION", "ForestClassifier", "ForestConfig", "TreeEnsemble", "load_model", "save_model"]
