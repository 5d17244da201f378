"""Exported scikit-learn decision trees and one fast, exact predictor for them.

Every tree-based classifier in lsn (the RGB-D detector's random forest, the laser
detector's random forest and single C4.5-like tree) is fitted with scikit-learn and then
exported to plain arrays (:class:`TreeEnsemble`): the nodes of all trees concatenated in
scikit-learn's own layout (``left``/``right`` child indices local to each tree, ``-1`` at
leaves), the probability of class 1 at each node, and ``start`` offsets of the trees.

Prediction rebuilds scikit-learn's compiled ``Tree`` objects from these numbers (no pickle:
only numeric arrays go in) and calls ``Tree.apply``; the mean leaf value over the trees,
accumulated tree by tree, equals ``predict_proba(X)[:, 1]`` of the scikit-learn model bit
for bit. The compiled trees are built when the ensemble is made (fit or load), so the first
prediction costs what the later ones do. :meth:`TreeEnsemble.apply_numpy` is a plain numpy
traversal used as a reference (and as the fallback should the compiled rebuild be unavailable).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from lsn.errors import InputError, ModelFileError

#: Most features a tree ensemble read from a file may split on.
MAX_FEATURES = 100_000

#: Names of the arrays of :meth:`TreeEnsemble.arrays` (the keys stored in model files).
TREE_ARRAYS = ("tree_left", "tree_right", "tree_feature", "tree_threshold", "tree_value", "tree_start")


@dataclass(frozen=True, eq=False)
class TreeEnsemble:
    """Binary decision trees as flat arrays.

    Attributes
    ----------
    left, right : ndarray of shape (n_nodes,) int64
        Child indices inside the node's own tree; ``-1`` at leaves.
    feature : ndarray of shape (n_nodes,) int64
        Split feature (ignored at leaves).
    threshold : ndarray of shape (n_nodes,) float64
        Go left when ``float32(x[feature]) <= threshold`` (scikit-learn's comparison).
    value : ndarray of shape (n_nodes,) float64
        Probability of class 1 at each node (used at leaves).
    start : ndarray of shape (n_trees + 1,) int64
        Tree ``i`` holds nodes ``start[i]:start[i + 1]``.
    n_features : int
    """

    left: np.ndarray
    right: np.ndarray
    feature: np.ndarray
    threshold: np.ndarray
    value: np.ndarray
    start: np.ndarray
    n_features: int

    def __post_init__(self) -> None:
        # compile now (at fit or load), not on the first prediction: building scikit-learn's
        # Tree objects (and importing scikit-learn) takes about a second
        try:
            compiled = _rebuild_sklearn_trees(self)
        except (ImportError, AttributeError, KeyError, TypeError, ValueError):  # another scikit-learn layout
            compiled = []
        object.__setattr__(self, "_compiled_trees", compiled)

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def from_sklearn(cls, model: Any) -> TreeEnsemble:
        """Export a fitted binary ``RandomForestClassifier`` or ``DecisionTreeClassifier`` (class 1 = positive)."""
        estimators = list(model.estimators_) if "estimators_" in vars(model) else [model]
        return cls.from_estimators(estimators, list(model.classes_), int(model.n_features_in_))

    @classmethod
    def from_estimators(cls, estimators: list[Any], classes: list[Any], n_features: int) -> TreeEnsemble:
        """Export fitted scikit-learn trees whose ``tree_.value`` columns are the labels ``classes``."""
        classes = [int(c) for c in classes]
        if classes not in ([0, 1], [1], [0]):
            raise InputError(f"trees must be binary with classes 0/1, got {classes}")
        pos = classes.index(1) if 1 in classes else None
        parts: dict[str, list[np.ndarray]] = {k: [] for k in TREE_ARRAYS[:-1]}
        starts = [0]
        for est in estimators:
            t = est.tree_
            v = t.value[:, 0, :].astype(np.float64)
            tot = v.sum(axis=1)
            parts["tree_left"].append(t.children_left.astype(np.int64))
            parts["tree_right"].append(t.children_right.astype(np.int64))
            parts["tree_feature"].append(t.feature.astype(np.int64))
            parts["tree_threshold"].append(t.threshold.astype(np.float64))
            val = v[:, pos] / np.where(tot > 0, tot, 1.0) if pos is not None else np.zeros(t.node_count)
            parts["tree_value"].append(val)
            starts.append(starts[-1] + t.node_count)
        arrays = {k: np.concatenate(v) for k, v in parts.items()}
        arrays["tree_start"] = np.asarray(starts, dtype=np.int64)
        return cls._make(arrays, n_features)

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], n_features: int) -> TreeEnsemble:
        """Trees from the arrays of :meth:`arrays` (e.g. read from a file); refuses inconsistent ones.

        Raises
        ------
        ModelFileError
            Missing arrays, wrong shapes, children before their parent or outside their tree, a
            node that is not the child of exactly one parent (not a tree), features outside
            ``0..n_features-1``, NaN thresholds, node values that are not probabilities in [0, 1].
        """
        missing = [k for k in TREE_ARRAYS if k not in arrays]
        if missing:
            raise ModelFileError(f"tree arrays: missing {', '.join(missing)}")
        try:
            ints = {k: np.asarray(arrays[k]).astype(np.int64, casting="same_kind")
                    for k in ("tree_left", "tree_right", "tree_feature", "tree_start")}
            flts = {k: np.asarray(arrays[k]).astype(np.float64, casting="same_kind")
                    for k in ("tree_threshold", "tree_value")}
        except TypeError as exc:
            raise ModelFileError(f"tree arrays: wrong dtype ({exc})") from exc
        out = {**ints, **flts}
        _check(out, int(n_features))
        return cls._make(out, int(n_features))

    @classmethod
    def _make(cls, a: dict[str, np.ndarray], n_features: int) -> TreeEnsemble:
        return cls(
            left=a["tree_left"], right=a["tree_right"], feature=a["tree_feature"],
            threshold=a["tree_threshold"], value=a["tree_value"], start=a["tree_start"], n_features=n_features,
        )

    # -- access -------------------------------------------------------------------------------

    @property
    def n_trees(self) -> int:
        """Number of trees."""
        return int(self.start.size - 1)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays saved to a model file (keys :data:`TREE_ARRAYS`)."""
        return {
            "tree_left": self.left, "tree_right": self.right, "tree_feature": self.feature,
            "tree_threshold": self.threshold, "tree_value": self.value, "tree_start": self.start,
        }

    # -- prediction ---------------------------------------------------------------------------

    def _checked(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x)
        if x.ndim != 2 or x.shape[1] != self.n_features:
            raise InputError(f"trees expect features of shape (n, {self.n_features}), got {x.shape}")
        return x

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Class-1 probability of each row of ``x`` (n_samples, n_features): mean leaf value; shape (n_samples,).

        Equals scikit-learn's ``predict_proba(x)[:, 1]`` exactly (same float32 comparisons, same
        tree-by-tree accumulation).
        """
        x = self._checked(x)
        n = x.shape[0]
        if n == 0:
            return np.zeros(0)
        compiled = self._compiled_trees
        acc = np.zeros(n)
        if not compiled:
            vals = self.apply_numpy(x)
            for i in range(self.n_trees):
                acc += vals[:, i]
        else:
            x32 = np.ascontiguousarray(x, dtype=np.float32)
            for i, tree in enumerate(compiled):
                acc += self.value[self.start[i] : self.start[i + 1]][tree.apply(x32)]
        return acc / self.n_trees

    def apply_numpy(self, x: np.ndarray) -> np.ndarray:
        """Leaf value of every tree for every sample by a plain numpy walk; shape (n_samples, n_trees)."""
        x = self._checked(x)
        xs = x.astype(np.float32).astype(np.float64)
        n, n_trees = xs.shape[0], self.n_trees
        node = np.zeros((n, n_trees), dtype=np.int64)
        base = self.start[:-1][None, :]
        rows = np.arange(n)[:, None]
        for _ in range(int(np.max(np.diff(self.start))) if n_trees else 0):
            g = node + base
            leaf = self.left[g] < 0
            if leaf.all():
                break
            f = np.where(leaf, 0, self.feature[g])
            go_left = xs[rows, f] <= self.threshold[g]
            node = np.where(leaf, node, np.where(go_left, self.left[g], self.right[g]))
        return self.value[node + base]


def _rebuild_sklearn_trees(ens: TreeEnsemble) -> list[Any]:
    """scikit-learn ``Tree`` objects holding the exported nodes (for the compiled ``apply``)."""
    from sklearn.tree._tree import NODE_DTYPE, Tree

    trees = []
    for i in range(ens.n_trees):
        a, b = int(ens.start[i]), int(ens.start[i + 1])
        nodes = np.zeros(b - a, dtype=NODE_DTYPE)
        nodes["left_child"] = ens.left[a:b]
        nodes["right_child"] = ens.right[a:b]
        nodes["feature"] = ens.feature[a:b]
        nodes["threshold"] = ens.threshold[a:b]
        nodes["n_node_samples"] = 1
        nodes["weighted_n_node_samples"] = 1.0
        pos = ens.value[a:b]
        values = np.ascontiguousarray(np.stack([1.0 - pos, pos], axis=1)[:, None, :])
        tree = Tree(ens.n_features, np.array([2], dtype=np.intp), 1)
        tree.__setstate__(
            {"max_depth": _tree_depth(ens.left[a:b], ens.right[a:b]), "node_count": b - a, "nodes": nodes, "values": values}
        )
        trees.append(tree)
    return trees


def _tree_depth(left: np.ndarray, right: np.ndarray) -> int:
    depth = np.zeros(left.size, dtype=np.int64)
    for i in np.flatnonzero(left >= 0):  # children always have larger indices than their parent
        depth[left[i]] = depth[i] + 1
        depth[right[i]] = depth[i] + 1
    return int(depth.max()) if depth.size else 0


def _check(a: dict[str, np.ndarray], n_features: int) -> None:
    starts = a["tree_start"]
    total = a["tree_left"].size
    if a["tree_left"].ndim != 1 or total == 0:
        raise ModelFileError("tree arrays: tree_left must be a non-empty 1-d array")
    if n_features > MAX_FEATURES:
        raise ModelFileError(f"tree arrays: n_features {n_features} is more than {MAX_FEATURES}")
    if starts.ndim != 1 or starts.size < 2 or starts[0] != 0 or starts[-1] != total or np.any(np.diff(starts) < 1):
        raise ModelFileError("tree arrays: tree_start does not partition the nodes")
    for key in ("tree_right", "tree_feature", "tree_threshold", "tree_value"):
        if a[key].shape != (total,):
            raise ModelFileError(f"tree arrays: {key} has shape {a[key].shape}, expected ({total},)")
    if n_features < 1:
        raise ModelFileError(f"tree arrays: n_features must be >= 1, got {n_features}")
    for i in range(starts.size - 1):
        s, e = int(starts[i]), int(starts[i + 1])
        lf, rt, ft = a["tree_left"][s:e], a["tree_right"][s:e], a["tree_feature"][s:e]
        leaf = lf < 0
        idx = np.arange(e - s)
        inner = ~leaf
        if np.any(rt[leaf] >= 0) or np.any(lf[inner] <= idx[inner]) or np.any(rt[inner] <= idx[inner]):
            raise ModelFileError(f"tree {i}: children must come after their parent")
        if np.any(lf[inner] >= e - s) or np.any(rt[inner] >= e - s):
            raise ModelFileError(f"tree {i}: a child index points outside the tree")
        parents = np.bincount(np.concatenate([lf[inner], rt[inner]]), minlength=e - s)
        if parents[0] != 0 or np.any(parents[1:] != 1):
            raise ModelFileError(f"tree {i}: not a tree (a node is the child of no or of several parents)")
        if np.any(ft[inner] < 0) or np.any(ft[inner] >= n_features):
            raise ModelFileError(f"tree {i}: a split uses a feature outside 0..{n_features - 1}")
        if np.any(np.isnan(a["tree_threshold"][s:e][inner])):
            raise ModelFileError(f"tree {i}: a split threshold is NaN")
    value = a["tree_value"]
    if not np.all(np.isfinite(value)):
        raise ModelFileError("tree arrays: leaf values are not finite")
    if np.any(value < 0.0) or np.any(value > 1.0):
        bad = value[(value < 0.0) | (value > 1.0)]
        raise ModelFileError(
            f"tree arrays: node values must be probabilities in [0, 1], got {bad.size} outside (e.g. {bad[0]:g}); "
            "edited or corrupt"
        )


__all__ = ["TREE_ARRAYS", "TreeEnsemble"]
