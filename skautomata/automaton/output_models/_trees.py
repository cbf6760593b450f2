"""A fitted HistGradientBoostingClassifier as plain arrays, and their compiled evaluator.

:class:`TreeEnsemble` holds what the classifier's ``predict_proba`` uses on
raw rows -- every tree's nodes on raw thresholds, the baseline raw score,
the link -- and evaluates it in a compiled kernel. It is what a model file
stores for the classifier and what the online observer runs at frame rate;
it is not a scikit-learn estimator.
"""

from __future__ import annotations

import numpy as np

from ..._core.trees import (LINKS, SIGMOID, link_row, link_rows, pack_trees, tree_emission_row,
                            tree_raw, tree_raw_row)

# the fields of the node arrays: name -> dtype
_NODE_FIELDS = {"feature": np.int64, "threshold": np.float64, "left": np.int64,
                "right": np.int64, "is_leaf": np.uint8, "value": np.float64,
                "nan_left": np.uint8}
# a "split on missing values" in scikit-learn has the threshold +inf: every number goes
# left, NaN right; the file keeps thresholds finite and marks those nodes in ``nan_split``
_FILE_FLAGS = ("is_leaf", "nan_left", "nan_split")


class TreeEnsemble:
    """The trees of a fitted ``HistGradientBoostingClassifier``, evaluated without it.

    Parameters
    ----------
    nodes : dict of str to ndarray
        The node arrays of all trees concatenated (see
        :mod:`skautomata._core.trees`): ``feature``, ``threshold``, ``left``,
        ``right``, ``is_leaf``, ``value``, ``nan_left``.
    starts : ndarray of int64 of shape (n_trees + 1,)
        Tree ``t`` holds the nodes ``starts[t]:starts[t + 1]``.
    baseline : ndarray of shape (n_trees_per_iteration,)
        The raw score before any tree.
    classes : ndarray of int64
        The classifier's ``classes_``.
    n_features : int

    Attributes
    ----------
    classes_ : ndarray
    n_features_in_ : int
    allows_nan : bool
        True: NaN follows each node's learnt direction.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn.ensemble import HistGradientBoostingClassifier
    >>> from skautomata.automaton.output_models._trees import TreeEnsemble
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(200, 2))
    >>> X[::7, 1] = np.nan
    >>> y = (X[:, 0] > 0).astype(int)
    >>> hgb = HistGradientBoostingClassifier(max_iter=10).fit(X, y)
    >>> trees = TreeEnsemble.from_estimator(hgb)
    >>> bool(np.allclose(trees.predict_proba(X), hgb.predict_proba(X), rtol=0, atol=1e-12))
    True
    """

    allows_nan = True

    def __init__(self, nodes, starts, baseline, classes, n_features):
        self.nodes = {k: np.ascontiguousarray(nodes[k], dtype=dt)
                      for k, dt in _NODE_FIELDS.items()}
        self.starts = np.ascontiguousarray(starts, dtype=np.int64)
        self.baseline = np.ascontiguousarray(baseline, dtype=np.float64)
        self.classes_ = np.asarray(classes, dtype=np.int64)
        self.n_features_in_ = int(n_features)
        self.link = SIGMOID if self.baseline.size == 1 else LINKS["softmax"]
        self._args = (*pack_trees(self.starts, *(self.nodes[k] for k in _NODE_FIELDS)),
                      self.baseline)

    @property
    def n_scores(self) -> int:
        """Raw scores per row (trees per iteration)."""
        return self.baseline.shape[0]

    def file_meta(self) -> dict:
        """How a model file names this evaluator."""
        return {"evaluator": "trees"}

    # ------------------------------------------------------------- export
    @staticmethod
    def supports(estimator) -> bool:
        """Whether ``estimator`` is a fitted HistGradientBoostingClassifier this can hold."""
        from sklearn.ensemble import HistGradientBoostingClassifier

        return type(estimator) is HistGradientBoostingClassifier and \
            hasattr(estimator, "_predictors") and not _categorical(estimator)

    @classmethod
    def from_estimator(cls, estimator) -> "TreeEnsemble":
        """The arrays of a fitted HistGradientBoostingClassifier (no categorical features).

        Raises
        ------
        ValueError
            If the estimator has categorical features (their bitsets are not
            supported) or is not a fitted HistGradientBoostingClassifier.
        """
        from sklearn.ensemble import HistGradientBoostingClassifier

        if type(estimator) is not HistGradientBoostingClassifier or \
                not hasattr(estimator, "_predictors"):
            raise ValueError(f"{estimator!r} is not a fitted HistGradientBoostingClassifier")
        if _categorical(estimator):
            raise ValueError("a HistGradientBoostingClassifier with categorical features "
                             "cannot be written as plain arrays (its category bitsets are not "
                             "supported); use pickle or joblib, from sources you trust")
        if getattr(estimator._loss, "__class__").__name__ not in ("HalfBinomialLoss",
                                                                  "HalfMultinomialLoss"):
            raise ValueError(f"the loss {type(estimator._loss).__name__} is not supported")
        trees = [predictor.nodes for iteration in estimator._predictors
                 for predictor in iteration]
        sizes = [len(t) for t in trees]
        starts = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        if trees:
            allnodes = np.concatenate(trees)
        else:  # pragma: no cover - scikit-learn always grows at least one iteration
            allnodes = np.zeros(0, dtype=[(k, dt) for k, dt in _NODE_FIELDS.items()])
        nodes = {"feature": allnodes["feature_idx"], "threshold": allnodes["num_threshold"],
                 "left": allnodes["left"], "right": allnodes["right"],
                 "is_leaf": allnodes["is_leaf"], "value": allnodes["value"],
                 "nan_left": allnodes["missing_go_to_left"]}
        baseline = np.asarray(estimator._baseline_prediction, dtype=float).ravel()
        if baseline.size != estimator.n_trees_per_iteration_:
            raise ValueError("the classifier's baseline prediction does not match its trees "
                             "per iteration")
        return cls(nodes, starts, baseline, estimator.classes_, estimator.n_features_in_)

    # ---------------------------------------------------------- inference
    def raw_row(self, x, raw):
        """The raw scores of one row (float64 array of n_features) into ``raw``."""
        tree_raw_row(x, *self._args, raw)

    def proba_row(self, x, raw, proba):
        """P(class | x) of one row into ``proba``, through the buffer ``raw``."""
        tree_raw_row(x, *self._args, raw)
        link_row(raw, self.link, proba)

    def emission_row(self, x, classes, prior, floor, weight, raw, given, out):
        """One row's scaled likelihood into ``out`` (see
        :func:`~skautomata._core.trees.scaled_likelihood_row`); returns its log scale."""
        return tree_emission_row(x, *self._args, self.link, classes, prior, floor, weight, raw,
                                 given, out)

    def predict_proba(self, X) -> np.ndarray:
        """Class posteriors of every row, as the classifier's ``predict_proba``."""
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has shape {X.shape}, expected (n, {self.n_features_in_})")
        return link_rows(tree_raw(X, *self._args), self.link)

    # --------------------------------------------------------- model file
    def to_arrays(self) -> dict:
        """The arrays of a model file (thresholds finite: +inf marked in ``nan_split``)."""
        out = {k: v.copy() for k, v in self.nodes.items()}
        split_on_nan = np.isposinf(out["threshold"])
        out["threshold"][split_on_nan] = 0.0
        out["nan_split"] = split_on_nan.astype(np.uint8)
        out["starts"] = self.starts
        out["baseline"] = self.baseline
        out["classes"] = self.classes_
        return out

    @classmethod
    def from_arrays(cls, arrays, *, n_states: int, n_features: int) -> "TreeEnsemble":
        """Rebuild from :meth:`to_arrays`, validating everything (``arrays``: StoredArrays).

        The nodes must form, tree by tree, a binary tree rooted at the
        tree's first node whose children come after their parent: every
        node but the root has exactly one parent, leaves have no children,
        features index the columns, thresholds and values are finite.
        """
        classes = _classes(arrays, n_states)
        n_classes = classes.size
        K = 1 if n_classes == 2 else n_classes
        baseline = arrays.array("baseline", shape=(K,))
        starts = arrays.array("starts", kind="i", ndim=1)
        if starts.size < 2 or starts[0] != 0 or np.any(np.diff(starts) < 1) or \
                (starts.size - 1) % K:
            arrays.fail(f"array 'starts' must rise from 0 by at least one node per tree, for "
                        f"a whole number of iterations of {K} trees")
        n_nodes = int(starts[-1])
        nodes = {}
        for name in ("feature", "left", "right", *_FILE_FLAGS):
            nodes[name] = arrays.array(name, shape=(n_nodes,), kind="i")
        for name in ("threshold", "value"):
            nodes[name] = arrays.array(name, shape=(n_nodes,))
        for name in _FILE_FLAGS:
            arrays.in_range(name, nodes[name], 0, 2)
        leaf = nodes["is_leaf"].astype(bool)
        inner = ~leaf
        tree_of = np.repeat(np.arange(starts.size - 1), np.diff(starts))
        local = np.arange(n_nodes) - starts[tree_of]
        size = np.diff(starts)[tree_of]
        if np.any(nodes["nan_split"][leaf]):
            arrays.fail("array 'nan_split' marks a leaf")
        arrays.in_range("feature", nodes["feature"][inner], 0, n_features)
        for side in ("left", "right"):
            child = nodes[side]
            if np.any(child[leaf] != 0):
                arrays.fail(f"a leaf has a {side} child (array '{side}' must be 0 on leaves, "
                            "as array 'is_leaf' says)")
            if np.any(child[inner] <= local[inner]) or np.any(child[inner] >= size[inner]):
                arrays.fail(f"array '{side}' holds a child outside its tree or not after its "
                            "parent")
        # each node but a tree's root has exactly one parent: with children after their
        # parents, the nodes of every tree then form one tree (no cycle, none unreachable)
        parents = np.zeros(n_nodes, dtype=np.int64)
        for side in ("left", "right"):
            np.add.at(parents, (starts[tree_of] + nodes[side])[inner], 1)
        expected = (local != 0).astype(np.int64)
        if np.any(parents != expected):
            node = int(np.flatnonzero(parents != expected)[0])
            arrays.fail(f"the nodes do not form trees: node {local[node]} of tree "
                        f"{tree_of[node]} has {parents[node]} parents")
        threshold = nodes["threshold"].copy()
        threshold[nodes["nan_split"].astype(bool)] = np.inf
        return cls({"feature": np.where(inner, nodes["feature"], 0), "threshold": threshold,
                    "left": nodes["left"], "right": nodes["right"], "is_leaf": nodes["is_leaf"],
                    "value": nodes["value"], "nan_left": nodes["nan_left"]},
                   starts, baseline, classes, n_features)


def _categorical(estimator) -> bool:
    mask = getattr(estimator, "is_categorical_", None)
    return mask is not None and bool(np.any(mask))


def _classes(arrays, n_states):
    """The classifier's classes_: increasing distinct state codes, at least two."""
    classes = arrays.array("classes", kind="i", ndim=1)
    if classes.size < 2 or np.any(np.diff(classes) <= 0):
        arrays.fail("array 'classes' must hold at least two increasing state codes")
    arrays.in_range("classes", classes, 0, n_states)
    return classes
