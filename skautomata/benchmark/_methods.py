"""The registry of compared methods (Sec. 4.2.2 of the paper, plus references).

Every built-in name maps to a builder of a :class:`Method`: the estimator and
typed fields saying whether it is a sequence model (it gets ``sequence_ids``
in ``fit`` and in prediction, through metadata routing), whether it reads the
discrete input column (the tractor's motion), whether it filters over time,
which method it pairs with and how it reads NaN.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import partial

import sklearn
from sklearn.compose import ColumnTransformer
from sklearn.ensemble import AdaBoostClassifier, HistGradientBoostingClassifier
from sklearn.experimental import enable_halving_search_cv  # noqa: F401
from sklearn.impute import SimpleImputer
from sklearn.model_selection import GridSearchCV, HalvingGridSearchCV, StratifiedKFold
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from skautomata.datasets import ZONE_ADJACENCY as ORCHARD_ADJACENCY  # noqa: F401 (re-exported)
from skautomata.datasets import ZONE_NAMES as ORCHARD_ZONES  # noqa: F401 (re-exported)
from skautomata.orchard import orchard_transition_mask

from .._warnings import warn
from ._crf import LinearChainCRFClassifier, import_crfsuite
from ._ghmm import GaussianMixtureHMMClassifier
from ._method import Method
from ._user_methods import user_method
from ._wrappers import (
    CalibratedSearchClassifier,
    PerFrameClassifier,
    SmoothedClassifier,
    TunedOnceClassifier,
    WindowFeaturesClassifier,
)

#: The frame classifiers: each classifies one row on its own and has an
#: ``<name>_over_time`` version (the automaton's observer over its posteriors).
FRAME_CLASSIFIERS = ("svm_linear", "svm_poly3", "svm_rbf", "svm_sigmoid", "adaboost", "hgb")
DEFAULT_METHODS = ("automaton", "automaton_per_frame", "automaton_topology", "svm_linear",
                   "svm_poly3", "svm_rbf", "svm_rbf_over_time", "svm_sigmoid", "adaboost",
                   "ghmm", "ghmm_per_frame", "hgb", "hgb_over_time", "selector")
#: The offline methods (each test row classified from its whole test sequence, the
#: rows after it too): the automaton's smoother and a linear-chain CRF (optional extra).
OFFLINE_METHODS = ("automaton_smoother", "crf")
#: The methods with a version fed window features, ``<name>_windows``: every frame
#: classifier and its over-time version (``make_methods(window_features=True)`` adds it
#: beside each of them in the run).
WINDOWED_METHODS = FRAME_CLASSIFIERS + tuple(f"{name}_over_time" for name in FRAME_CLASSIFIERS)
#: Every built-in name: the defaults, the over-time versions of the other frame
#: classifiers, the offline methods and the versions fed window features.
BUILTIN_METHODS = DEFAULT_METHODS + ("svm_linear_over_time", "svm_poly3_over_time",
                                     "svm_sigmoid_over_time", "adaboost_over_time"
                                     ) + OFFLINE_METHODS + tuple(
                                         f"{name}_windows" for name in WINDOWED_METHODS)


#: Inner folds of the over-time methods' output weight: default run, ``--full``.
OVER_TIME_CV = {"default": 2, "full": 3}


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


@dataclass(frozen=True)
class _Context:
    """What the built-in methods are built for: the data's shape and the run's settings."""

    classes: object = None
    n_signals: int | None = None
    n_inputs: int = 0
    still_level: int = 0
    has_nan: bool = False
    quick: bool = False
    random_state: int = 0
    full: bool = False

    @property
    def frame_input(self):
        return self.n_inputs >= 1


class _Skip(Exception):
    """A built-in method that does not apply to the data (e.g. it needs an input column)."""


_NAN_NOTE = "; NaN: training median plus a 0/1 missing indicator per signal"
_INPUT_NOTE = "; the motion input as one more feature column"
_SVM_KERNELS = {"svm_linear": "linear", "svm_poly3": "poly", "svm_rbf": "rbf",
                "svm_sigmoid": "sigmoid"}


def _automaton(ctx):
    return Method("automaton", _automaton_pipeline(ctx.random_state), sequence=True,
                  over_time=True, nan_handling="own level", reference=True,
                  description="OptimisedQuantiser -> StochasticAutomatonClassifier, "
                              "all transitions allowed, output_weight='auto' (the paper's "
                              "comparison); NaN is its own level; filters each test "
                              "sequence causally")


def _automaton_per_frame(ctx):
    per_frame = _with_requests(PerFrameClassifier(_automaton_pipeline(ctx.random_state)))
    return Method("automaton_per_frame", per_frame,
                  sequence=True, pair_of="automaton", nan_handling="own level",
                  description="the automaton pipeline fitted on the training sequences "
                              "as above, but every test row its own sequence "
                              "(sequence_ids=arange): no temporal context")


def _automaton_topology(ctx):
    if ctx.n_inputs < 1 or ctx.n_signals is None or ctx.classes is None:
        raise _Skip("needs an input column (--input)")
    moving = orchard_transition_mask(ctx.classes, 2, still_level=0)[1]
    topo = "all moves allowed" if moving.all() else "orchard topology of Fig. 2"
    build = partial(_automaton_input_pipeline, classes=ctx.classes, n_inputs=ctx.n_inputs,
                    still_level=ctx.still_level)
    return Method("automaton_topology", build(ctx.n_signals), sequence=True, uses_input=True,
                  over_time=True, nan_handling="own level", input_drives_transitions=True,
                  build=build,
                  description=f"automaton with the motion input driving the transitions "
                              f"({topo}; standing still forbids state changes)")


def _ghmm_method(ctx):
    return Method("ghmm", _ghmm(ctx.random_state, ctx.has_nan), sequence=True, over_time=True,
                  nan_handling="imputed" if ctx.has_nan else "estimator",
                  description="supervised GHMM: 2-component GaussianMixture per state on "
                              "standardised features, counted transitions, causal forward "
                              "filter" + (_NAN_NOTE if ctx.has_nan else ""))


def _ghmm_per_frame(ctx):
    per_frame = _with_requests(PerFrameClassifier(_ghmm(ctx.random_state, ctx.has_nan)))
    return Method("ghmm_per_frame", per_frame,
                  sequence=True, pair_of="ghmm",
                  nan_handling="imputed" if ctx.has_nan else "estimator",
                  description="the GHMM, every test row its own sequence "
                              "(sequence_ids=arange): its per-state mixtures and prior only")


def _frame_method(name, ctx):
    """A built-in frame classifier (one of :data:`FRAME_CLASSIFIERS`)."""
    nan_note = _NAN_NOTE if ctx.has_nan else ""
    imputed = "imputed" if ctx.has_nan else "estimator"
    if name in _SVM_KERNELS:
        kernel = _SVM_KERNELS[name]
        search = ("exhaustive grid search on 3" if ctx.full else
                  "successive-halving grid search on 2")
        est = _svm(kernel, ctx.quick, ctx.random_state, ctx.has_nan, full=ctx.full)
        text = (f"SVC({kernel}{', degree 3' if kernel == 'poly' else ''}) on standardised "
                f"features, {search} inner folds of the training fold, then sigmoid "
                f"calibration of the chosen SVC on {2 if ctx.quick else 3} inner folds "
                "(probabilities never see the test fold)" + nan_note)
        nan, cost = imputed, 1
    elif name == "adaboost":
        est = AdaBoostClassifier(DecisionTreeClassifier(max_depth=1), n_estimators=10,
                                 random_state=ctx.random_state)
        if ctx.has_nan:
            est = make_pipeline(_imputer(), est)
        text = ("AdaBoost, at most 10 decision stumps (its probabilities are "
                "normalised weighted votes)" + nan_note)
        nan, cost = imputed, 3
    else:
        est = HistGradientBoostingClassifier(max_iter=20 if ctx.quick else 100,
                                             random_state=ctx.random_state)
        text = "HistGradientBoostingClassifier (a modern per-frame reference; reads NaN)"
        nan, cost = "native", 2
    return Method(name, est, uses_input=ctx.frame_input, nan_handling=nan, cost_rank=cost,
                  jit=False, description=text + (_INPUT_NOTE if ctx.frame_input else ""))


def _over_time_method(base, ctx):
    """The automaton's observer over the frame classifier ``base``."""
    frame = _frame_method(base, ctx)
    searched = isinstance(frame.estimator, CalibratedSearchClassifier)
    cv = OVER_TIME_CV["full" if ctx.full else "default"]
    tuning = (f"; the output weight chosen on {cv} inner folds of the training fold "
              f"(the classifier fitted {cv + 1} times)")
    if searched:
        tuning += ("; every fit of the SVM inside (inner folds of the output weight, then "
                   "all of the training fold) re-runs its search" if ctx.full else
                   f"; the SVM's search runs once on the training fold (as for {base}, "
                   "same parameters), then every fit of it inside (inner folds of the "
                   "output weight, then all of the training fold) calibrates those "
                   "parameters without searching again")
    return Method(f"{base}_over_time", _over_time(frame.estimator, tune_once=not ctx.full, cv=cv),
                  sequence=True, uses_input=ctx.frame_input, over_time=True, pair_of=base,
                  nan_handling=frame.nan_handling, cost_rank=0,
                  description=f"StochasticAutomatonClassifier(output_model={base} as "
                              "above): the automaton's causal observer over the "
                              f"classifier's scaled posteriors, same features as {base}, "
                              "counted transitions (all allowed), output_weight='auto'"
                              + tuning + (_INPUT_NOTE if ctx.frame_input else ""))


_WINDOW_TEXT = ("fed WindowFeatures() of the same columns: the raw values, and the mean, "
                "standard deviation and change over the last 5 and 15 rows of their sequence "
                "(never a later row or another sequence; computed on the training and on the "
                "test sequences of each fold apart, the ids routed)")


def _windowed_method(name, ctx):
    """The method ``name`` (a frame classifier or its over-time version) fed window features."""
    # the first rows of a sequence have undefined window statistics (NaN): the methods that
    # cannot read NaN get the imputer with missing indicators whatever the raw data holds
    inner = _BUILDERS[name](dataclasses.replace(ctx, has_nan=True))
    return Method(f"{name}_windows", _with_requests(WindowFeaturesClassifier(inner.estimator)),
                  sequence=True, uses_input=inner.uses_input, over_time=True,
                  pair_of=f"{inner.pair_of}_windows" if inner.over_time else None,
                  window_of=name, nan_handling=inner.nan_handling, cost_rank=inner.cost_rank,
                  description=f"{name} {_WINDOW_TEXT}; {name}: {inner.description}")


def _selector_for(n_signals, **params):
    """The selector for ``n_signals`` signal columns, the input column (if any) after them."""
    from skautomata.model_selection import SequenceModelSelector

    if "input_features" in params:
        params = dict(params, input_features=[n_signals])
    # one process, as every method of the comparison runs on one core
    return _with_requests(SequenceModelSelector(**{"n_jobs": None, **params}))


def _selector(ctx):
    """The model selector over the default candidates, with the data's input column."""
    params, note = {"cv": 2 if ctx.quick else 3}, "all transitions allowed"
    if ctx.frame_input and ctx.n_signals is not None:
        params["input_features"] = [ctx.n_signals]
        if ctx.classes is not None:
            params["transition_mask"] = orchard_transition_mask(ctx.classes, ctx.n_inputs,
                                                                still_level=ctx.still_level)
            note = ("the motion input driving the transitions as in automaton_topology "
                    "(standing still forbids state changes)")
    build = partial(_selector_for, **params)
    return Method("selector", build(ctx.n_signals), sequence=True,
                  uses_input=ctx.frame_input, over_time=True,
                  input_drives_transitions=ctx.frame_input, choice_attribute="best_name_",
                  cost_rank=0, build=build if ctx.frame_input else None,
                  description=f"SequenceModelSelector: of its default candidates (the "
                              f"quantised automata with joint and independent outputs, the "
                              f"automaton over gradient boosting and over a logistic model) "
                              f"the one of least log-loss on {params['cv']} folds of whole "
                              f"training sequences, refitted on the training fold; {note}; "
                              "filters each test sequence causally")


def _automaton_smoother(ctx):
    smoother = _with_requests(SmoothedClassifier(_automaton_pipeline(ctx.random_state)))
    return Method("automaton_smoother", smoother, sequence=True, offline=True,
                  nan_handling="own level",
                  description="the automaton pipeline fitted as `automaton`, its test "
                              "probabilities from forward-backward smoothing "
                              "(predict_proba_smoothed): P(z_k | whole test sequence), offline")


def _crf(ctx):
    import_crfsuite()  # ImportError naming the extra: the method is skipped with that note
    crf = LinearChainCRFClassifier()
    return Method("crf", crf, sequence=True, offline=True, nan_handling="indicator",
                  cost_rank=2, jit=False,
                  description=f"linear-chain CRF (sklearn-crfsuite, L-BFGS, c1={crf.c1}, "
                              f"c2={crf.c2}, at most {crf.max_iterations} iterations, every "
                              "transition possible) on the standardised signals, NaN as a "
                              "missing-indicator feature; test probabilities are its marginals "
                              "P(z_k | whole test sequence), offline")


#: Built-in name -> builder of its :class:`Method`.
_BUILDERS = {"automaton": _automaton, "automaton_per_frame": _automaton_per_frame,
             "automaton_topology": _automaton_topology, "ghmm": _ghmm_method,
             "ghmm_per_frame": _ghmm_per_frame, "selector": _selector,
             "automaton_smoother": _automaton_smoother, "crf": _crf,
             **{name: partial(_frame_method, name) for name in FRAME_CLASSIFIERS},
             **{f"{name}_over_time": partial(_over_time_method, name)
                for name in FRAME_CLASSIFIERS}}
_BUILDERS.update({f"{name}_windows": partial(_windowed_method, name)
                  for name in WINDOWED_METHODS})


def with_window_features(names):
    """``names`` with the version fed window features after each method that has one.

    Parameters
    ----------
    names : list of str or estimator
        Method names (or estimators, kept as they are).

    Returns
    -------
    names : list
        Every name of :data:`WINDOWED_METHODS` followed by ``<name>_windows``
        (unless already there).

    Examples
    --------
    >>> from skautomata.benchmark._methods import with_window_features
    >>> with_window_features(["automaton", "hgb", "hgb_over_time"])
    ['automaton', 'hgb', 'hgb_windows', 'hgb_over_time', 'hgb_over_time_windows']
    """
    out = []
    for spec in names:
        out.append(spec)
        if isinstance(spec, str) and spec in WINDOWED_METHODS and f"{spec}_windows" not in names:
            out.append(f"{spec}_windows")
    return out


def make_methods(names=None, *, classes=None, n_signals=None, n_inputs=0, still_level=0,
                 has_nan=False, quick=False, random_state=0, full=False,
                 window_features=False):
    """Build the compared methods.

    Parameters
    ----------
    names : sequence of (str, estimator or Method), default=None
        Built-in names (``DEFAULT_METHODS``: ``automaton``,
        ``automaton_per_frame``, ``automaton_topology``, ``svm_linear``,
        ``svm_poly3``, ``svm_rbf``, ``svm_rbf_over_time``, ``svm_sigmoid``,
        ``adaboost``, ``ghmm``, ``ghmm_per_frame``, ``hgb``, ``hgb_over_time``;
        also ``svm_linear_over_time``, ``svm_poly3_over_time``,
        ``svm_sigmoid_over_time`` and ``adaboost_over_time``), a dotted class
        path (``sklearn.ensemble.RandomForestClassifier``), ``module:Class``,
        an estimator object, or a :class:`Method` (taken as it is). ``None``:
        all of ``DEFAULT_METHODS``.
        ``<m>_per_frame`` is the sequence model ``<m>`` with every test row its
        own sequence (:class:`PerFrameClassifier`); ``<m>_over_time`` is the
        automaton's observer over the frame classifier ``<m>``'s posteriors.
        ``selector`` is :class:`~skautomata.model_selection.SequenceModelSelector`
        (its choice per fold recorded in the results' ``chosen`` column).
        ``<m>_windows`` (``m`` a frame classifier or its over-time version,
        :data:`WINDOWED_METHODS`) is ``m`` fed
        :class:`~skautomata.preprocessing.WindowFeatures` of the same columns
        (:class:`WindowFeaturesClassifier`: computed per sequence, inside each
        fold); ``hgb_over_time_windows`` is paired with ``hgb_windows`` as
        over time with per frame, so the report tells what the window
        features add from what the automaton adds over them.
        The offline methods (``offline=True``: a test row's probabilities use
        its whole test sequence): ``automaton_smoother``, the ``automaton``
        pipeline predicting with its smoother (:class:`SmoothedClassifier`),
        and ``crf``, a :class:`LinearChainCRFClassifier` (needs the optional
        extra ``pip install skautomata[crf]``; skipped with a warning without).
    classes : array-like, default=None
        Sorted class labels (used by the orchard topology).
    n_signals : int, default=None
        Number of signal columns (the input column, if any, comes after).
    n_inputs : int, default=0
        Levels of the input column; 0 when there is none
        (``automaton_topology`` is then skipped). With an input column, every
        frame classifier and its over-time version read it as one more
        feature (``Method.uses_input``); ``automaton_topology`` uses it to
        drive its transitions, and so does ``selector`` (its candidates get it
        as their automata's input, with the same transition mask);
        ``automaton``, ``automaton_per_frame``, the GHMM and the offline
        methods do not read it (the paper's comparison).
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
    window_features : bool, default=False
        Add ``<m>_windows`` after every method ``m`` of ``names`` that has
        one (:func:`with_window_features`): each frame classifier and each
        over-time method is then also run on the same window features.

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
    names = list(DEFAULT_METHODS if names is None else names)
    if window_features:
        names = with_window_features(names)
    ctx = _Context(classes=classes, n_signals=n_signals, n_inputs=n_inputs,
                   still_level=still_level, has_nan=has_nan, quick=quick,
                   random_state=random_state, full=full)
    out = []
    with sklearn.config_context(enable_metadata_routing=True):
        for spec in names:
            if isinstance(spec, Method):
                out.append(spec)
                continue
            if not isinstance(spec, str) or spec not in _BUILDERS:
                out.append(user_method(spec, random_state, BUILTIN_METHODS))
                continue
            try:
                out.append(_BUILDERS[spec](ctx))
            except (ImportError, _Skip) as exc:
                warn(f"method {spec} skipped: {exc}")
    return out
