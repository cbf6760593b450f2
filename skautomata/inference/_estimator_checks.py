"""What an estimator read from a model file will compute with, checked before it is used.

skops rebuilds an estimator from the types it names, but not the consistency of its fitted
arrays: a tree whose child points past its nodes, or a coefficient matrix of another shape,
reads cleanly and then crashes (or reads outside its buffers) at the first prediction. Each
type the model file reads by default has a check here of every array its prediction reads;
a type without one is read only when the caller trusts it by name.
"""

from __future__ import annotations

import numpy as np

_TREES = ("sklearn.tree._classes.DecisionTreeClassifier",
          "sklearn.tree._classes.ExtraTreeClassifier")
_FORESTS = ("sklearn.ensemble._forest.RandomForestClassifier",
            "sklearn.ensemble._forest.ExtraTreesClassifier")
_TREE_LEAF = -1
_COVARIANCE_TYPES = ("full", "tied", "diag", "spherical")
_DUMMY_STRATEGIES = ("prior", "most_frequent", "uniform", "stratified")


class InvalidEstimator(ValueError):
    """An estimator whose fitted arrays are inconsistent, or of a type no check covers."""


def type_name(obj) -> str:
    """``module.qualified_name`` of an object's type, as skops names it."""
    return f"{type(obj).__module__}.{type(obj).__qualname__}"


def _fail(message):
    raise InvalidEstimator(message)


def _attr(est, name):
    if not hasattr(est, name):
        _fail(f"{type(est).__name__} has no fitted {name!r}")
    return getattr(est, name)


def _array(est, name, shape=None, kind="f", ndim=None):
    """A fitted array attribute: numeric, finite, of the given shape."""
    a = _attr(est, name)
    if not isinstance(a, np.ndarray) or a.dtype.kind not in ("iu" if kind == "i" else "fiu"):
        _fail(f"{type(est).__name__}.{name} is not a numeric array")
    if shape is not None and a.shape != tuple(shape):
        _fail(f"{type(est).__name__}.{name} has shape {a.shape}, expected {tuple(shape)}")
    if ndim is not None and a.ndim != ndim:
        _fail(f"{type(est).__name__}.{name} has {a.ndim} dimensions, expected {ndim}")
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        _fail(f"{type(est).__name__}.{name} holds NaN or infinite values")
    return a


def _positive_int(est, name):
    value = _attr(est, name)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or value < 1:
        _fail(f"{type(est).__name__}.{name} must be a positive integer")
    return int(value)


def _n_features(est):
    return _positive_int(est, "n_features_in_")


def _classes(est):
    """The classes: one dimension, at least one, unique, numbers or strings (not objects)."""
    classes = _attr(est, "classes_")
    if not isinstance(classes, np.ndarray) or classes.ndim != 1 or classes.size == 0 \
            or classes.dtype.kind not in "iufU" or np.unique(classes).size != classes.size \
            or (classes.dtype.kind == "f" and not np.all(np.isfinite(classes))):
        _fail(f"{type(est).__name__}.classes_ must be a non-empty array of distinct numbers "
              "or strings")
    return classes


def _single_output(est):
    if _attr(est, "n_outputs_") != 1:
        _fail(f"{type(est).__name__} must have one output")


def _probabilities(est, name, shape, positive=False):
    a = _array(est, name, shape)
    if np.any(a < 0) or abs(a.sum() - 1) > 1e-6 or (positive and np.any(a <= 0)):
        _fail(f"{type(est).__name__}.{name} must be {'positive ' if positive else ''}"
              "probabilities summing to one")
    return a


# ------------------------------------------------------------------ trees
def check_tree(tree, n_features: int, n_classes: int) -> None:
    """A fitted ``sklearn.tree._tree.Tree`` of one output is a tree over its nodes.

    Every child is a node or the leaf marker (both or neither), every node is reached exactly
    once from the root (so there is no cycle and no node outside the tree), internal nodes
    split on a column below ``n_features`` at a finite threshold, and the leaf values are
    finite, non-negative and of shape ``(node_count, 1, n_classes)``.
    """
    if type_name(tree) != "sklearn.tree._tree.Tree":
        _fail(f"a tree is a {type(tree).__name__}, not a Tree")
    if tree.n_features != n_features or tree.n_outputs != 1 or \
            list(tree.n_classes) != [n_classes]:
        _fail(f"a tree has {tree.n_features} features, {tree.n_outputs} outputs and classes "
              f"{list(tree.n_classes)}; its classifier {n_features}, 1 and [{n_classes}]")
    count = tree.node_count
    if count < 1:
        _fail("a tree has no nodes")
    left, right = np.asarray(tree.children_left), np.asarray(tree.children_right)
    feature, threshold = np.asarray(tree.feature), np.asarray(tree.threshold)
    leaf = left == _TREE_LEAF
    if np.any(leaf != (right == _TREE_LEAF)):
        _fail("a tree node has one child")
    internal = ~leaf
    children = np.concatenate([left[internal], right[internal]])
    if children.size and (children.min() < 1 or children.max() >= count):
        _fail("a tree node's child is outside the tree")
    # every node but the root is the child of exactly one node, and every node is reached
    # from the root: with count - 1 child links that is a tree, with no cycle
    seen = np.bincount(children, minlength=count)
    if seen[0] != 0 or np.any(seen[1:] != 1):
        _fail("a tree's nodes do not form one tree from its root")
    reached, depth, frontier = 1, 0, np.array([0])
    while True:
        frontier = frontier[internal[frontier]]
        if not frontier.size:
            break
        frontier = np.concatenate([left[frontier], right[frontier]])
        reached, depth = reached + frontier.size, depth + 1
        if reached > count:
            _fail("a tree's nodes do not form one tree from its root")
    if reached != count:
        _fail("a tree has nodes its root does not reach")
    if tree.max_depth < depth:
        _fail(f"a tree's max_depth {tree.max_depth} is below its depth {depth}")
    if np.any((feature[internal] < 0) | (feature[internal] >= n_features)) or \
            not np.all(np.isfinite(threshold[internal])):
        _fail(f"a tree splits on a column outside 0..{n_features - 1} or at a non-finite "
              "threshold")
    value = np.asarray(tree.value)
    if value.shape != (count, 1, n_classes) or not np.all(np.isfinite(value)) or \
            np.any(value < 0):
        _fail("a tree's values must be finite and non-negative, one row of classes per node")


def _check_decision_tree(est, trusted):
    n_features = _n_features(est)
    classes = _classes(est)
    _single_output(est)
    if _attr(est, "n_classes_") != classes.size:
        _fail(f"{type(est).__name__}.n_classes_ does not match its classes_")
    check_tree(_attr(est, "tree_"), n_features, classes.size)


def _check_forest(est, trusted):
    n_features = _n_features(est)
    classes = _classes(est)
    _single_output(est)
    if _attr(est, "n_classes_") != classes.size:
        _fail(f"{type(est).__name__}.n_classes_ does not match its classes_")
    trees = _attr(est, "estimators_")
    if not isinstance(trees, list) or not trees:
        _fail(f"{type(est).__name__}.estimators_ must be a non-empty list")
    for tree in trees:
        if type_name(tree) not in _TREES:
            _fail(f"{type(est).__name__} holds a {type(tree).__name__}, not a tree classifier")
        _check_decision_tree(tree, trusted)
        if tree.n_features_in_ != n_features or tree.classes_.shape != classes.shape or \
                np.any(tree.classes_ != np.arange(classes.size)):
            _fail(f"a tree of {type(est).__name__} has other features or classes")


# --------------------------------------------------------- other classifiers
def _check_gaussian_nb(est, trusted):
    n_features, classes = _n_features(est), _classes(est)
    shape = (classes.size, n_features)
    _array(est, "theta_", shape)
    if np.any(_array(est, "var_", shape) <= 0):
        _fail("GaussianNB.var_ must be positive")
    _probabilities(est, "class_prior_", (classes.size,), positive=True)


def _check_logistic(est, trusted):
    n_features, classes = _n_features(est), _classes(est)
    if classes.size < 2:
        _fail("LogisticRegression must have at least two classes")
    rows = 1 if classes.size == 2 else classes.size
    _array(est, "coef_", (rows, n_features))
    _array(est, "intercept_", (rows,))


def _check_dummy(est, trusted):
    classes = _classes(est)
    _single_output(est)
    if _attr(est, "n_classes_") != classes.size or \
            getattr(est, "_strategy", None) not in _DUMMY_STRATEGIES:
        _fail(f"DummyClassifier must use one of the strategies {list(_DUMMY_STRATEGIES)}, "
              "with n_classes_ its classes")
    _probabilities(est, "class_prior_", (classes.size,))
    _n_features(est)


# ---------------------------------------------------------- density models
def _check_gaussian_mixture(est, trusted):
    n_features = _n_features(est)
    kind = _attr(est, "covariance_type")
    if kind not in _COVARIANCE_TYPES:
        _fail(f"GaussianMixture.covariance_type must be one of {list(_COVARIANCE_TYPES)}")
    means = _array(est, "means_", ndim=2)
    k = means.shape[0]
    if means.shape != (k, n_features) or k < 1:
        _fail(f"GaussianMixture.means_ has shape {means.shape}, expected (components, "
              f"{n_features})")
    _probabilities(est, "weights_", (k,), positive=True)
    shape = {"full": (k, n_features, n_features), "tied": (n_features, n_features),
             "diag": (k, n_features), "spherical": (k,)}[kind]
    for name in ("covariances_", "precisions_", "precisions_cholesky_"):
        _array(est, name, shape)
    cholesky = est.precisions_cholesky_
    if kind in ("full", "tied"):
        diagonal = np.diagonal(cholesky, axis1=-2, axis2=-1)
        if np.any(diagonal <= 0) or np.any(np.tril(cholesky, -1) != 0):
            _fail("GaussianMixture.precisions_cholesky_ must be upper triangular with a "
                  "positive diagonal")
    elif np.any(cholesky <= 0):
        _fail("GaussianMixture.precisions_cholesky_ must be positive")


# ------------------------------------------------------------ preprocessing
def _check_standard_scaler(est, trusted):
    n_features = _n_features(est)
    for name, flag in (("mean_", "with_mean"), ("scale_", "with_std")):
        if getattr(est, flag, True) or getattr(est, name, None) is not None:
            a = _array(est, name, (n_features,))
            if name == "scale_" and np.any(a <= 0):
                _fail("StandardScaler.scale_ must be positive")


def _check_min_max_scaler(est, trusted):
    n_features = _n_features(est)
    for name in ("scale_", "min_", "data_min_", "data_max_", "data_range_"):
        _array(est, name, (n_features,))
    low_high = getattr(est, "feature_range", None)
    if not isinstance(low_high, (tuple, list)) or len(low_high) != 2 or \
            not all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool)
                    and np.isfinite(v) for v in low_high) or not low_high[0] < low_high[1]:
        _fail("MinMaxScaler.feature_range must be two increasing finite numbers")


def _check_max_abs_scaler(est, trusted):
    if np.any(_array(est, "scale_", (_n_features(est),)) <= 0):
        _fail("MaxAbsScaler.scale_ must be positive")


def _check_robust_scaler(est, trusted):
    n_features = _n_features(est)
    for name, flag in (("center_", "with_centering"), ("scale_", "with_scaling")):
        if getattr(est, flag, True) or getattr(est, name, None) is not None:
            a = _array(est, name, (n_features,))
            if name == "scale_" and np.any(a <= 0):
                _fail("RobustScaler.scale_ must be positive")


def _check_pca(est, trusted):
    n_features = _n_features(est)
    components = _array(est, "components_", ndim=2)
    k = components.shape[0]
    if components.shape != (k, n_features) or k < 1 or _attr(est, "n_components_") != k:
        _fail(f"PCA.components_ has shape {components.shape}, expected (n_components_, "
              f"{n_features})")
    _array(est, "mean_", (n_features,))
    if np.any(_array(est, "explained_variance_", (k,)) < 0):
        _fail("PCA.explained_variance_ must be non-negative")


def _columns_out(step):
    """The number of columns a checked transformer gives."""
    if type_name(step) == "sklearn.decomposition._pca.PCA":
        return step.n_components_
    return getattr(step, "n_features_in_", None)


def _check_pipeline(est, trusted):
    steps = _attr(est, "steps")
    if not isinstance(steps, list) or not steps or \
            not all(isinstance(s, tuple) and len(s) == 2 and isinstance(s[0], str)
                    for s in steps):
        _fail("Pipeline.steps must be a non-empty list of (name, estimator)")
    fitted = [s for _, s in steps if s is not None and not isinstance(s, str)]
    if not fitted or any(isinstance(s, str) and s != "passthrough" for _, s in steps):
        _fail("a Pipeline's steps must be estimators, or 'passthrough'")
    for step in fitted:
        check_estimator(step, trusted)
    for before, after in zip(fitted, fitted[1:]):
        # a step the caller trusts unchecked may change the columns in its own way
        if type_name(before) in CHECKS and \
                getattr(after, "n_features_in_", None) != _columns_out(before):
            _fail("a step of a Pipeline does not take the columns the step before gives")


#: the check of each type the model file reads by default
CHECKS = {
    **dict.fromkeys(_TREES, _check_decision_tree),
    **dict.fromkeys(_FORESTS, _check_forest),
    "sklearn.naive_bayes.GaussianNB": _check_gaussian_nb,
    "sklearn.linear_model._logistic.LogisticRegression": _check_logistic,
    "sklearn.dummy.DummyClassifier": _check_dummy,
    "sklearn.mixture._gaussian_mixture.GaussianMixture": _check_gaussian_mixture,
    "sklearn.preprocessing._data.StandardScaler": _check_standard_scaler,
    "sklearn.preprocessing._data.MinMaxScaler": _check_min_max_scaler,
    "sklearn.preprocessing._data.MaxAbsScaler": _check_max_abs_scaler,
    "sklearn.preprocessing._data.RobustScaler": _check_robust_scaler,
    "sklearn.decomposition._pca.PCA": _check_pca,
    "sklearn.pipeline.Pipeline": _check_pipeline,
}


def check_estimator(est, trusted=frozenset()) -> None:
    """Check an estimator (or a list of them, ``None`` allowed) read from a model file.

    Parameters
    ----------
    est : object
        What skops read.
    trusted : set of str
        Types the caller trusts by name: read as they are when no check covers them.

    Raises
    ------
    InvalidEstimator
        An inconsistent estimator, or one of a type neither checked nor trusted.
    """
    if isinstance(est, list):
        for e in est:
            if e is not None:
                check_estimator(e, trusted)
        return
    name = type_name(est)
    check = CHECKS.get(name)
    if check is not None:
        check(est, trusted)
    elif name not in trusted:
        _fail(f"no check covers a {name}: trust it by name to read it")
