"""The registry of compared methods (Sec. 4.2.2 of the paper, plus references).

Every method is a scikit-learn estimator wrapped in a :class:`Method` that says
whether it is a sequence model (it gets ``sequence_ids`` in ``fit`` and in
prediction, through metadata routing) and whether it reads the discrete input
column (the tractor's motion).
"""

from __future__ import annotations

import importlib
import inspect
from functools import partial
from dataclasses import dataclass, field

import sklearn
from sklearn.base import clone
from sklearn.compose import ColumnTransformer
from sklearn.ensemble import AdaBoostClassifier, HistGradientBoostingClassifier
from sklearn.impute import SimpleImputer
from sklearn.experimental import enable_halving_search_cv  # noqa: F401
from sklearn.model_selection import GridSearchCV, HalvingGridSearchCV, StratifiedKFold
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from skautomata.datasets import ZONE_ADJACENCY as ORCHARD_ADJACENCY  # noqa: F401 (re-exported)
from skautomata.datasets import ZONE_NAMES as ORCHARD_ZONES
from skautomata.orchard import orchard_transition_mask

from ._ghmm import GaussianMixtureHMMClassifier
from ._wrappers import CalibratedSearchClassifier, PerFrameClassifier, TunedOnceClassifier

DEFAULT_METHODS = ("automaton", "automaton_per_frame", "automaton_topology", "svm_linear",
                   "svm_poly3", "svm_rbf", "svm_rbf_over_time", "svm_sigmoid", "adaboost",
                   "ghmm", "ghmm_per_frame", "hgb", "hgb_over_time")
#: Every built-in name: the defaults plus the over-time versions of the other
#: frame classifiers.
BUILTIN_METHODS = DEFAULT_METHODS + ("svm_linear_over_time", "svm_poly3_over_time",
                                     "svm_sigmoid_over_time", "adaboost_over_time")


@dataclass
class Method:
    """A compared method.

    Attributes
    ----------
    name : str
        Key in results and figures.
    estimator : estimator
        Unfitted scikit-learn estimator (cloned for every fold).
    sequence : bool
        Gets ``sequence_ids`` in ``fit``, ``predict`` and ``predict_proba``.
    uses_input : bool
        Reads the discrete input column (appended as the last column).
    description : str
        One line for the report.
    extra : dict
        ``"build"``: a callable ``build(n_signals) -> estimator`` for
        estimators whose columns depend on the number of signals (used by
        the scaling study); ``"jit": False``: nothing is compiled on first
        use, so the runner does not warm the method up before timing it.

    Examples
    --------
    >>> from sklearn.tree import DecisionTreeClassifier
    >>> from skautomata.benchmark import Method
    >>> Method("tree", DecisionTreeClassifier(max_depth=3), description="a shallow tree").sequence
    False
    """

    name: str
    estimator: object
    sequence: bool = False
    uses_input: bool = False
    description: str = ""
    extra: dict = field(default_factory=dict)


def _zone_numbers(classes):
    """Map class labels to orchard zone numbers 1..4, or None if they are not zones."""
    classes = list(classes)
    if len(classes) != 4:
        return None
    try:
        nums = [int(c) for c in classes]
    except (TypeError, ValueError):
        names = [str(c).strip().lower() for c in classes]
        lookup = {}
        for z, zname in ORCHARD_ZONES.items():
            for key in (zname, zname.split()[0]):
                lookup[key] = z
        nums = [lookup.get(n) for n in names]
        return nums if None not in nums and len(set(nums)) == 4 else None
    if sorted(nums) == [1, 2, 3, 4]:
        return nums
    if sorted(nums) == [0, 1, 2, 3]:
        return [n + 1 for n in nums]
    return None


#: Parameter grids of the SVM kernels (Sec. 4.2.2), searched on every training fold.
SVM_GRIDS = {
    "linear": {"svc__C": [0.1, 1.0, 10.0]},
    "poly": {"svc__C": [0.1, 1.0, 10.0], "svc__coef0": [0.0, 1.0]},
    "rbf": {"svc__C": [0.1, 1.0, 10.0, 100.0], "svc__gamma": ["scale", 0.01, 0.1, 1.0]},
    "sigmoid": {"svc__C": [0.1, 1.0, 10.0], "svc__gamma": ["scale", 0.01, 0.1],
                "svc__coef0": [0.0, 1.0]},
}


def _imputer():
    """Median imputation plus one 0/1 "was missing" column per column with NaN.

    How often a signal is missing depends on the state (y_vp is NaN in 74 %
    of open-field frames and 3 % of dense-tree frames), so the indicator is
    information the automaton (NaN is its own level) and HistGradientBoosting
    (native NaN) already read; without it the other baselines would lose it.
    """
    return SimpleImputer(strategy="median", add_indicator=True)


def _svm(kernel, quick, random_state, impute, full=False):
    """Tuned, calibrated SVC pipeline.

    ``full=True``: exhaustive :class:`~sklearn.model_selection.GridSearchCV`
    over :data:`SVM_GRIDS` on 3 inner folds; ``full=False``: successive halving
    (:class:`~sklearn.model_selection.HalvingGridSearchCV`, factor 3) over the
    same grid on 2 inner folds (most of a search's time is the fixed cost of
    each of its many small fits, so the fold count sets its length). The
    chosen configuration is then sigmoid-calibrated on 3 inner folds of the
    training fold (:class:`CalibratedSearchClassifier`; quick: 2).
    """
    grid = SVM_GRIDS[kernel]
    if quick:
        grid = {k: v[:2] for k, v in grid.items()}
    svc = SVC(kernel=kernel, degree=3, max_iter=200_000)
    steps = ([_imputer()] if impute else []) + [StandardScaler(), svc]
    pipe = make_pipeline(*steps)
    inner = StratifiedKFold(n_splits=2 if quick else 3, shuffle=True, random_state=random_state)
    if full:
        search = GridSearchCV(pipe, grid, cv=inner, n_jobs=1, refit=False)
    else:
        search_cv = StratifiedKFold(n_splits=2, shuffle=True, random_state=random_state)
        search = HalvingGridSearchCV(pipe, grid, cv=search_cv, factor=3, n_jobs=1, refit=False,
                                     random_state=random_state)
    return CalibratedSearchClassifier(search, method="sigmoid", cv=inner)


def _with_requests(est, *, fit=True):
    """Ask for ``sequence_ids`` in fit (optionally), predict and predict_proba."""
    if fit:
        est = est.set_fit_request(sequence_ids=True)
    return est.set_predict_request(sequence_ids=True).set_predict_proba_request(sequence_ids=True)


def _automaton_pipeline(random_state):
    from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier

    sac = _with_requests(StochasticAutomatonClassifier())
    return Pipeline([("quantise", OptimisedQuantiser()), ("automaton", sac)])


def _automaton_input_pipeline(n_signals, classes, n_inputs, still_level):
    from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier

    mask = orchard_transition_mask(classes, n_inputs, still_level=still_level)
    columns = ColumnTransformer(
        [("quantise", OptimisedQuantiser(), list(range(n_signals))),
         ("input", "passthrough", [n_signals])], remainder="drop")
    sac = _with_requests(StochasticAutomatonClassifier(input_features=[n_signals],
                                                       transition_mask=mask))
    return Pipeline([("columns", columns), ("automaton", sac)])


#: Inner folds of the over-time methods' output weight: default run, ``--full``.
OVER_TIME_CV = {"default": 2, "full": 3}


def _over_time(frame_classifier, tune_once=False, cv=3):
    """The automaton's causal observer over a frame classifier's posteriors.

    ``StochasticAutomatonClassifier(output_model=frame_classifier)``: counted
    transitions (all allowed), the classifier's scaled likelihoods
    P(z | x) / P(z) as outputs, ``output_weight="auto"``; X is exactly what
    the frame classifier reads. ``tune_once`` (a searched SVM, default run):
    wrapped in :class:`TunedOnceClassifier`, so the parameter search runs once
    on the training fold, as for the frame classifier on its own, instead of
    once more in every inner fold of the output weight's cross-fitting.
    ``cv``: inner folds of that cross-fitting (the frame classifier is fitted
    ``cv + 1`` times).
    """
    from skautomata import StochasticAutomatonClassifier

    automaton = _with_requests(StochasticAutomatonClassifier(output_model=frame_classifier,
                                                             cv=cv))
    if tune_once and isinstance(frame_classifier, CalibratedSearchClassifier):
        return _with_requests(TunedOnceClassifier(automaton))
    return automaton


def _ghmm(random_state, impute):
    ghmm = _with_requests(GaussianMixtureHMMClassifier(n_components=2, random_state=random_state))
    steps = ([("impute", _imputer())] if impute else [])
    return Pipeline(steps + [("scale", StandardScaler()), ("ghmm", ghmm)])


def _user_method(spec, random_state):
    """A user estimator: an object, a class name in sklearn, or ``module:Class``.

    Only scikit-learn classifiers are accepted (``sklearn.base.is_classifier``
    of an instance): a dotted path naming a function, a transformer or a class
    that cannot be created without arguments is a ``ValueError`` saying so,
    and nothing named by it is called except the class itself.
    """
    from sklearn.base import is_classifier

    hint = "give a scikit-learn classifier class such as sklearn.ensemble.RandomForestClassifier"
    if isinstance(spec, str):
        modname, _, clsname = spec.rpartition(":") if ":" in spec else spec.rpartition(".")
        if not modname:
            raise ValueError(
                f"unknown method {spec!r}: use one of {', '.join(BUILTIN_METHODS)}, "
                "a dotted class path such as sklearn.ensemble.RandomForestClassifier, "
                "or module:Class")
        try:
            cls = getattr(importlib.import_module(modname), clsname)
        except (ImportError, AttributeError) as exc:
            raise ValueError(f"cannot import method {spec!r}: {exc}") from None
        if not inspect.isclass(cls) or not all(
                callable(getattr(cls, m, None)) for m in ("fit", "predict", "get_params")):
            what = "class" if inspect.isclass(cls) else type(cls).__name__
            raise ValueError(f"method {spec!r} is a {what}, not a scikit-learn classifier; "
                             f"{hint}")
        try:
            est = cls()
        except Exception as exc:  # a required argument, or a failing constructor
            raise ValueError(f"method {spec!r} cannot be created without arguments "
                             f"({type(exc).__name__}: {exc}); {hint}") from None
        name = clsname
    else:
        name = type(spec).__name__
        try:
            est = clone(spec)
        except TypeError:
            raise ValueError(f"method object {name} is not a scikit-learn estimator; "
                             f"{hint}") from None
    try:
        classifier = is_classifier(est)
    except Exception:  # not an estimator at all
        classifier = False
    if not classifier:
        label = repr(spec) if isinstance(spec, str) else f"object {name}"
        raise ValueError(f"method {label} is not a classifier "
                         f"(sklearn.base.is_classifier is False); {hint}")
    if "random_state" in est.get_params():
        est.set_params(random_state=random_state)
    sequence = "sequence_ids" in inspect.signature(est.fit).parameters
    if sequence:
        for what in ("fit", "predict", "predict_proba"):
            setter = getattr(est, f"set_{what}_request", None)
            if setter is not None:
                est = setter(sequence_ids=True)
    return Method(name, est, sequence=sequence, description=f"user estimator {name}")


def make_methods(names=None, *, classes=None, n_signals=None, n_inputs=0, still_level=0,
                 has_nan=False, quick=False, random_state=0, full=False):
    """Build the compared methods.

    Parameters
    ----------
    names : sequence of (str or estimator), default=None
        Built-in names (``DEFAULT_METHODS``: ``automaton``,
        ``automaton_per_frame``, ``automaton_topology``, ``svm_linear``,
        ``svm_poly3``, ``svm_rbf``, ``svm_rbf_over_time``, ``svm_sigmoid``,
        ``adaboost``, ``ghmm``, ``ghmm_per_frame``, ``hgb``, ``hgb_over_time``;
        also ``svm_linear_over_time``, ``svm_poly3_over_time``,
        ``svm_sigmoid_over_time`` and ``adaboost_over_time``), a dotted class
        path (``sklearn.ensemble.RandomForestClassifier``), ``module:Class``,
        or an estimator object. ``None``: all of ``DEFAULT_METHODS``.
        ``<m>_per_frame`` is the sequence model ``<m>`` with every test row its
        own sequence (:class:`PerFrameClassifier`); ``<m>_over_time`` is the
        automaton's observer over the frame classifier ``<m>``'s posteriors.
    classes : array-like, default=None
        Sorted class labels (used by the orchard topology).
    n_signals : int, default=None
        Number of signal columns (the input column, if any, comes after).
    n_inputs : int, default=0
        Levels of the input column; 0 when there is none
        (``automaton_topology`` is then skipped). With an input column, every
        frame classifier and its over-time version read it as one more
        feature (``Method.uses_input``); ``automaton_topology`` uses it to
        drive its transitions; ``automaton``, ``automaton_per_frame`` and the
        GHMM do not read it (the paper's comparison).
    still_level : int, default=0
        Input level meaning "standing still".
    has_nan : bool, default=False
        Put ``SimpleImputer(strategy="median", add_indicator=True)`` in front
        of the methods that cannot read NaN (SVMs, AdaBoost, the GHMM): the
        median plus a 0/1 "was missing" column per signal with NaN. The
        automaton (NaN is its own level) and HistGradientBoosting read NaN
        natively.
    quick : bool, default=False
        Smaller SVM grids and boosting for a fast run.
    random_state : int, default=0
        Seed given to every randomised estimator.
    full : bool, default=False
        The exhaustive configuration: SVM tuning by ``GridSearchCV`` on 3
        inner folds, and the over-time methods re-run their classifier's
        search in each of their 3 inner folds. ``False`` (the default run):
        successive halving (``HalvingGridSearchCV``, factor 3) over the same
        grids on 2 inner folds; the over-time methods choose their output
        weight on 2 inner folds and an SVM inside them is tuned once on the
        training fold (:class:`TunedOnceClassifier`). Either way the chosen
        SVC is sigmoid-calibrated on inner folds of the training fold, so
        every SVM has probabilities.

    Returns
    -------
    methods : list of Method
        Built inside ``sklearn.config_context(enable_metadata_routing=True)``;
        methods whose dependencies are missing are left out with a warning.

    Examples
    --------
    >>> from skautomata.benchmark import make_methods
    >>> [m.name for m in make_methods(["svm_rbf", "adaboost", "ghmm"], quick=True)]
    ['svm_rbf', 'adaboost', 'ghmm']
    >>> [m.name for m in make_methods(["automaton_per_frame", "hgb_over_time"])]
    ['automaton_per_frame', 'hgb_over_time']
    """
    import warnings

    names = list(DEFAULT_METHODS if names is None else names)
    out = []
    with sklearn.config_context(enable_metadata_routing=True):
        for spec in names:
            if not isinstance(spec, str) or spec not in BUILTIN_METHODS:
                out.append(_user_method(spec, random_state))
                continue
            try:
                out.append(_builtin(spec, classes=classes, n_signals=n_signals,
                                    n_inputs=n_inputs, still_level=still_level,
                                    has_nan=has_nan, quick=quick, random_state=random_state,
                                    full=full))
            except ImportError as exc:
                warnings.warn(f"method {spec} skipped: {exc}", stacklevel=2)
            except _Skip as exc:
                warnings.warn(f"method {spec} skipped: {exc}", stacklevel=2)
    return out


_NAN_NOTE = "; NaN: training median plus a 0/1 missing indicator per signal"
_INPUT_NOTE = "; the motion input as one more feature column"


class _Skip(Exception):
    pass


#: Frame classifiers, their "over time" version (the automaton's observer over
#: their posteriors) and sequence models' "per frame" version (every test row
#: its own sequence) are named ``<base>_over_time`` and ``<base>_per_frame``.
OVER_TIME_SUFFIX, PER_FRAME_SUFFIX = "_over_time", "_per_frame"


def temporal_pairs(names):
    """Pairs (per-frame method, over-time method) among ``names``.

    Parameters
    ----------
    names : iterable of str
        Method names of a run.

    Returns
    -------
    pairs : list of (str, str, str)
        ``(base, per_frame, over_time)``: ``<base>_per_frame`` pairs with the
        sequence model ``<base>``, ``<base>_over_time`` with the frame
        classifier ``<base>``; only pairs whose two methods are both present.

    Examples
    --------
    >>> from skautomata.benchmark import temporal_pairs
    >>> temporal_pairs(["automaton", "automaton_per_frame", "hgb", "hgb_over_time", "ghmm"])
    [('automaton', 'automaton_per_frame', 'automaton'), ('hgb', 'hgb', 'hgb_over_time')]
    """
    names = list(names)
    out = []
    for m in names:
        if m.endswith(PER_FRAME_SUFFIX) and m[:-len(PER_FRAME_SUFFIX)] in names:
            base = m[:-len(PER_FRAME_SUFFIX)]
            out.append((base, m, base))
        elif m.endswith(OVER_TIME_SUFFIX) and m[:-len(OVER_TIME_SUFFIX)] in names:
            base = m[:-len(OVER_TIME_SUFFIX)]
            out.append((base, base, m))
    order = {m: k for k, m in enumerate(names)}
    return sorted(out, key=lambda t: order[t[0]])


_SVM_KERNELS = {"svm_linear": "linear", "svm_poly3": "poly", "svm_rbf": "rbf",
                "svm_sigmoid": "sigmoid"}


def _frame_classifier(name, *, has_nan, quick, random_state, full):
    """Estimator and description of a built-in frame classifier."""
    if name in _SVM_KERNELS:
        kernel = _SVM_KERNELS[name]
        search = ("exhaustive grid search on 3" if full else
                  "successive-halving grid search on 2")
        return (_svm(kernel, quick, random_state, has_nan, full=full),
                f"SVC({kernel}{', degree 3' if kernel == 'poly' else ''}) on standardised "
                f"features, {search} inner folds of the training fold, then sigmoid "
                f"calibration of the chosen SVC on {2 if quick else 3} inner folds "
                "(probabilities never see the test fold)" + (_NAN_NOTE if has_nan else ""))
    if name == "adaboost":
        est = AdaBoostClassifier(DecisionTreeClassifier(max_depth=1), n_estimators=10,
                                 random_state=random_state)
        if has_nan:
            est = make_pipeline(_imputer(), est)
        return est, ("AdaBoost, at most 10 decision stumps (its probabilities are "
                     "normalised weighted votes)" + (_NAN_NOTE if has_nan else ""))
    if name == "hgb":
        est = HistGradientBoostingClassifier(max_iter=20 if quick else 100,
                                             random_state=random_state)
        return est, "HistGradientBoostingClassifier (a modern per-frame reference; reads NaN)"
    raise ValueError(f"unknown method {name!r}")  # pragma: no cover


def _builtin(name, *, classes, n_signals, n_inputs, still_level, has_nan, quick, random_state,
             full=False):
    frame_input = n_inputs >= 1
    if name == "automaton":
        return Method(name, _automaton_pipeline(random_state), sequence=True,
                      description="OptimisedQuantiser -> StochasticAutomatonClassifier, "
                                  "all transitions allowed, output_weight='auto' (the paper's "
                                  "comparison); NaN is its own level; filters each test "
                                  "sequence causally")
    if name == "automaton_per_frame":
        return Method(name, PerFrameClassifier(_automaton_pipeline(random_state)),
                      sequence=True,
                      description="the automaton pipeline fitted on the training sequences "
                                  "as above, but every test row its own sequence "
                                  "(sequence_ids=arange): no temporal context")
    if name == "automaton_topology":
        if n_inputs < 1 or n_signals is None or classes is None:
            raise _Skip("needs an input column (--input)")
        zones = _zone_numbers(classes)
        topo = "orchard topology of Fig. 2" if zones is not None else "all moves allowed"
        build = partial(_automaton_input_pipeline, classes=classes, n_inputs=n_inputs,
                        still_level=still_level)
        return Method(name, build(n_signals), sequence=True, uses_input=True,
                      extra={"build": build},
                      description=f"automaton with the motion input driving the transitions "
                                  f"({topo}; standing still forbids state changes)")
    if name == "ghmm":
        return Method(name, _ghmm(random_state, has_nan), sequence=True,
                      description="supervised GHMM: 2-component GaussianMixture per state on "
                                  "standardised features, counted transitions, causal forward "
                                  "filter (hmmlearn)" + (_NAN_NOTE if has_nan else ""))
    if name == "ghmm_per_frame":
        return Method(name, PerFrameClassifier(_ghmm(random_state, has_nan)), sequence=True,
                      description="the GHMM, every test row its own sequence "
                                  "(sequence_ids=arange): its per-state mixtures and prior only")
    if name.endswith(OVER_TIME_SUFFIX):
        base = name[:-len(OVER_TIME_SUFFIX)]
        est, _ = _frame_classifier(base, has_nan=has_nan, quick=quick,
                                   random_state=random_state, full=full)
        searched = isinstance(est, CalibratedSearchClassifier)
        cv = OVER_TIME_CV["full" if full else "default"]
        tuning = (f"; the output weight chosen on {cv} inner folds of the training fold "
                  f"(the classifier fitted {cv + 1} times)")
        if searched:
            tuning += ("; every fit of the SVM inside (inner folds of the output weight, then "
                      "all of the training fold) re-runs its search" if full else
                      f"; the SVM's search runs once on the training fold (as for {base}, "
                      "same parameters), then every fit of it inside (inner folds of the "
                      "output weight, then all of the training fold) calibrates those "
                      "parameters without searching again")
        return Method(name, _over_time(est, tune_once=not full, cv=cv), sequence=True,
                      uses_input=frame_input,
                      description=f"StochasticAutomatonClassifier(output_model={base} as "
                                  "above): the automaton's causal observer over the "
                                  f"classifier's scaled posteriors, same features as {base}, "
                                  "counted transitions (all allowed), output_weight='auto'"
                                  + tuning + (_INPUT_NOTE if frame_input else ""))
    est, text = _frame_classifier(name, has_nan=has_nan, quick=quick,
                                  random_state=random_state, full=full)
    return Method(name, est, uses_input=frame_input, extra={"jit": False},
                  description=text + (_INPUT_NOTE if frame_input else ""))
