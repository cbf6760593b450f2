"""Any other scikit-learn estimator in a model file: skops' safe format, types from a list.

skops (``skops.io``) writes an estimator as a JSON schema and numpy arrays
and rebuilds it without pickle. A model file accepts only the types named in
:data:`TRUSTED_TYPES`: every type the schema names must be on it, checked
before skops reads anything else, and skops is given the same list. The
estimator's bytes are bounded like the model file's own members. No function
is on the list (skops would look it up by name), so an estimator holding
one (a ``FunctionTransformer``, a HistGradientBoosting model with
categorical features) is refused.
"""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np

#: the only types a model file's skops section may name (module.qualified_name)
TRUSTED_TYPES = (
    # containers, numbers and arrays
    "builtins.dict", "builtins.list", "builtins.tuple", "builtins.str", "builtins.int",
    "builtins.float", "builtins.bool", "builtins.NoneType", "numpy.ndarray", "numpy.dtype",
    "numpy.float64", "numpy.float32", "numpy.int64", "numpy.int32", "numpy.uint64",
    "numpy.uint32", "numpy.uint8", "numpy.int8", "numpy.bool_", "numpy.bool",
    "numpy.random.mtrand.RandomState", "numpy.random._generator.Generator",
    "numpy.random._pcg64.PCG64",
    # classifiers
    "sklearn.naive_bayes.GaussianNB", "sklearn.naive_bayes.BernoulliNB",
    "sklearn.naive_bayes.MultinomialNB", "sklearn.naive_bayes.ComplementNB",
    "sklearn.naive_bayes.CategoricalNB",
    "sklearn.discriminant_analysis.LinearDiscriminantAnalysis",
    "sklearn.discriminant_analysis.QuadraticDiscriminantAnalysis",
    "sklearn.linear_model._logistic.LogisticRegression",
    "sklearn.linear_model._logistic.LogisticRegressionCV",
    "sklearn.linear_model._stochastic_gradient.SGDClassifier",
    "sklearn.svm._classes.SVC", "sklearn.svm._classes.NuSVC",
    "sklearn.tree._classes.DecisionTreeClassifier", "sklearn.tree._classes.ExtraTreeClassifier",
    "sklearn.tree._classes.DecisionTreeRegressor", "sklearn.tree._tree.Tree",
    "sklearn.ensemble._forest.RandomForestClassifier",
    "sklearn.ensemble._forest.ExtraTreesClassifier",
    "sklearn.ensemble._gb.GradientBoostingClassifier", "sklearn.dummy.DummyClassifier",
    "sklearn._loss.loss.HalfBinomialLoss", "sklearn._loss.loss.HalfMultinomialLoss",
    "sklearn._loss._loss.CyHalfBinomialLoss", "sklearn._loss._loss.CyHalfMultinomialLoss",
    "sklearn._loss.link.LogitLink", "sklearn._loss.link.MultinomialLogit",
    "sklearn._loss.link.Interval",
    "sklearn.neighbors._classification.KNeighborsClassifier",
    "sklearn.neighbors._kd_tree.KDTree", "sklearn.neighbors._ball_tree.BallTree",
    "sklearn.metrics._dist_metrics.EuclideanDistance64",
    "sklearn.neural_network._multilayer_perceptron.MLPClassifier",
    "sklearn.neural_network._stochastic_optimizers.AdamOptimizer",
    "sklearn.neural_network._stochastic_optimizers.SGDOptimizer",
    "sklearn.preprocessing._label.LabelBinarizer", "sklearn.preprocessing._label.LabelEncoder",
    # density models (one per state)
    "sklearn.mixture._gaussian_mixture.GaussianMixture",
    "sklearn.mixture._bayesian_mixture.BayesianGaussianMixture",
    "sklearn.neighbors._kde.KernelDensity",
    # preprocessing in front of either
    "sklearn.pipeline.Pipeline", "sklearn.preprocessing._data.StandardScaler",
    "sklearn.preprocessing._data.MinMaxScaler", "sklearn.preprocessing._data.RobustScaler",
    "sklearn.preprocessing._data.MaxAbsScaler", "sklearn.impute._base.SimpleImputer",
    "sklearn.decomposition._pca.PCA",
)
_TRUSTED = frozenset(TRUSTED_TYPES)
_MAX_EXPANSION = 64
_SLACK_BYTES = 2**20
_MAX_MEMBERS = 100_000
_MAX_DEPTH = 200


class UntrustedContent(ValueError):
    """Estimator bytes that name a type off the list, or are not skops' format."""


def _skops():
    try:
        import skops.io
    except ImportError as exc:
        raise ImportError("writing or reading this estimator in a model file needs skops: "
                          "pip install 'skautomata[skops]'") from exc
    return skops.io


def schema_types(schema) -> set:
    """Every ``module.class`` a skops schema names (iteratively: no recursion limit)."""
    found, stack = set(), [(schema, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > _MAX_DEPTH:
            raise UntrustedContent("the estimator's schema is nested too deeply")
        if isinstance(node, dict):
            if "__class__" in node:
                module, name = node.get("__module__"), node.get("__class__")
                if not isinstance(module, str) or not isinstance(name, str):
                    raise UntrustedContent("the estimator's schema names a malformed type")
                found.add(f"{module}.{name}")
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)
    return found


def _check(data: bytes) -> None:
    """Bounded sizes and only trusted types, before skops reads the content."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            members = archive.infolist()
            if len(members) > _MAX_MEMBERS:
                raise UntrustedContent(f"{len(members)} members in the estimator's bytes")
            total = sum(info.file_size for info in members)
            if total > _MAX_EXPANSION * len(data) + _SLACK_BYTES:
                raise UntrustedContent(f"the estimator's bytes expand to {total:,} bytes from "
                                       f"{len(data):,}: refused")
            schema = json.loads(archive.read("schema.json").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, ValueError, UnicodeDecodeError, RecursionError,
            EOFError, OSError) as exc:
        if isinstance(exc, UntrustedContent):
            raise
        raise UntrustedContent(f"the estimator's bytes are not skops' format "
                               f"({type(exc).__name__})") from exc
    untrusted = sorted(schema_types(schema) - _TRUSTED)
    if untrusted:
        raise UntrustedContent(f"the estimator names types that are not trusted: {untrusted} "
                               "(only skautomata's TRUSTED_TYPES are read)")


def dumps(estimator) -> np.ndarray:
    """The estimator in skops' format as uint8 bytes; ValueError if a type is not trusted."""
    data = _skops().dumps(estimator)
    try:
        _check(data)
    except UntrustedContent as exc:
        raise ValueError(f"{type(estimator).__name__} cannot be written to a model file: {exc}; "
                         "use pickle or joblib, from sources you trust") from exc
    return np.frombuffer(data, dtype=np.uint8).copy()


def loads(array: np.ndarray):
    """The estimator of :func:`dumps`; :class:`UntrustedContent` on anything not trusted."""
    data = np.ascontiguousarray(array, dtype=np.uint8).tobytes()
    _check(data)
    skops_io = _skops()
    try:
        return skops_io.loads(data, trusted=list(TRUSTED_TYPES))
    except Exception as exc:  # skops raises many kinds on malformed content
        raise UntrustedContent(f"skops could not read the estimator ({type(exc).__name__}: "
                               f"{exc})") from exc
