"""The stochastic automaton S = (N_z, N_v, N_w, L, P(z_0)) as a scikit-learn classifier."""

from __future__ import annotations

import warnings
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone

from .._warnings import warn
from .._sklearn_compat import HasMethods, Interval, StrOptions, fit_context
from .._labels import (
           check_class_labels,
           check_label_types,
           check_marker_not_a_class,
           check_unlabelled_marker,
           unlabelled_labels,
           warn_one_class,
)
from .._atomic import keeps_previous_fit
from ._continuation import BatchContinuation
from ._encoding import InputEncoding
from ._explain import Explaining
from ._identification import count_steps, identify, identify_counts
from ._inference import SequenceInference
from ._partial_labels import PartialLabelEM, PartialLabelFolds, PartialLabels
from ._tuning import (UNLABELLED_WEIGHT_GRID, Choice, FoldModels, choose,
                      choices_without_each_fold, choose_unlabelled_weight, held_out_scores,
                      score_choices)
from .output_models import (LabelledSteps, OutputModel, TunableOutputModel, make_output_model,
                            output_model_class, registered_names, tuning_grid)


_ONE_STATE = ("the automaton has a single state and gives it to every step, unlabelled ones "
              "too, with probability 1")

class StochasticAutomatonClassifier(SequenceInference, Explaining, InputEncoding,
                                    BatchContinuation, ClassifierMixin, BaseEstimator):
    """Stochastic automaton identified from labelled sequences, with a recursive observer.

    The automaton has discrete inputs v, states z (the classes) and outputs
    w, and the behavioural function

        L(z', w | z, v) = P(z_{k+1} = z', w_k = w | z_k = z, v_k = v),

    identified by frequency counts inside each labelled sequence (Sec. 3.4).
    :meth:`predict_proba` is the causal observer of Eq. 1-2: P(z_k | v_0..k,
    w_0..k), evaluated recursively with no look-ahead. Offline smoothing and
    Viterbi decoding are explicit methods.

    Parameters
    ----------
    input_features : list of int or str, default=None
        Columns of X that are discrete inputs v (non-negative integers, e.g.
        0 standing still / 1 moving) rather than outputs. ``None``: a single
        input value. With one input column, input value ``v`` is row ``v`` of
        a 3-D ``transition_mask``; several input columns combine in row-major
        order of their ranges (``input_radices_``).
    output_model : str, OutputModel or estimator, default="joint"
        How the outputs w (all columns that are not inputs) enter L. Each
        output model keeps its own settings as its parameters (reachable as
        ``output_model__<name>`` in a grid search); a string is a model's
        name, made with its defaults:

        * ``"joint"`` (the paper's), :class:`~skautomata.automaton.JointOutputModel`:
          w is the tuple of all output columns, L = T(z' | z, v) Q(w | z, v, z')
          with Q the joint frequency counts, backed off hierarchically (per
          transition, then per state) to the factorised model prod_j P(w_j | z)
          with Witten-Bell weights, its strength chosen on held-out sequences
          (``smoothing="auto"``). A tuple never seen in training gets the
          factorised probability, so the joint model is never blind.
        * ``"independent"``, :class:`~skautomata.automaton.IndependentOutputModel`:
          L = T(z' | z, v) prod_j P(w_j | z).
        * a scikit-learn **classifier** (with ``predict_proba``), fitted on
          the raw output columns: scaled likelihoods P'(z | x) / P'(z), its
          posteriors and its training prior both mixed with a floor of the
          uniform distribution chosen on held-out sequences (wrap it in
          :class:`~skautomata.automaton.ClassifierOutputModel` to set the
          floor).
        * a **density model** (with ``score_samples``, e.g.
          ``GaussianMixture``): one clone per state, fitted on that state's
          rows, gives p(x | z).
        * your own :class:`~skautomata.automaton.OutputModel`, cloned and
          fitted like the built-in ones.

        With an estimator, X holds raw continuous signals (NaN only where the
        estimator accepts it) besides the integer input columns; no quantiser
        is needed.
    transition_mask : array-like of bool of shape (N, N) or (n_inputs, N, N), default=None
        Feasible transitions z -> z' (the topology) between the N states,
        ordered as ``classes_``; per input if 3-D (e.g. standing still forbids state
        changes). ``None``: all transitions allowed. Forbidden transitions
        have probability zero even if the labels contain them (a warning
        then says how many counts were dropped).
    transition_bias : float >= 0, default=1.0
        The paper's bias: a pseudo-count added to every feasible transition
        never seen in training (seen ones keep their counts), before each
        (state, input) row is normalised. It acts the same way in every
        output model: ``transition_matrix_`` is the marginal of L over w.
    output_weight : float > 0 or "auto", default="auto"
        Exponent g on the output likelihood: L = T Q^g (joint), T prod_j
        P(w_j | z)^g (independent), T (P'(z | x) / P'(z))^g (classifier).
        ``1`` is the paper. ``g < 1`` tempers over-confident outputs (many
        columns, a classifier's sharp posteriors). ``"auto"``: chosen from
        ``OUTPUT_WEIGHT_GRID`` by the held-out log-loss of the causal
        observer, in ``cv`` folds over whole training sequences (contiguous
        pieces when there are fewer sequences than folds); the models of
        each fold are identified on the other folds only (the counting
        models from the sum of the other folds' counts, with no refit;
        estimators refitted there). Each fold is scored on at most 20,000
        of its held-out steps: all of them in a smaller fold, else whole
        sequences (or contiguous pieces of 2,500 steps of longer ones)
        spread evenly over the fold, the same on every fit (no
        randomness): the scoring of the candidates stops growing with the
        rows there. The default because it is what makes
        the probabilities mean what they say (on the orchard and two real
        data sets, the held-out log-loss fell 3 to 6 times against g = 1); set
        ``output_weight=1`` for the paper's automaton. The temporal strength
        and a tunable output model's parameter left at ``"auto"`` (the joint
        model's back-off ``smoothing``, a classifier's emission ``floor``) are
        chosen with it, each keeping its reference value unless another is
        better by more than one standard error of the per-fold differences.
    temporal_strength : float in [0, 1] or "auto", default="auto"
        How much the transition model counts: the transitions in use are
        T_s = s T + (1 - s) P(z_0), P(z_0) restricted to the feasible
        successors of each row (``transition_mask`` still holds). ``1`` is the
        automaton; ``0`` predicts every step from P(z_0), a frame model: over a
        classifier with ``output_weight=1`` and floor 0
        (``ClassifierOutputModel(clf, floor=0)``) and without
        ``transition_mask``, it gives the classifier's posteriors re-weighted
        by P(z_0) / P_c(z), P_c the prior the classifier was trained under,
        so it equals the classifier's own ``predict_proba`` when
        ``initial_distribution_`` is that prior: ``initial_state="frequency"``
        with no ``class_weight``, or the same ``class_weight`` given to the
        classifier itself. With a mask each step's prediction is P(z_0)
        restricted to the feasible successors of the last belief's states,
        so it does not. ``"auto"``: with
        ``output_weight="auto"``, chosen from ``TEMPORAL_STRENGTH_GRID``
        (0, 0.5, 1) on the same held-out log-loss, where s = 1 gives way only
        to a strength whose log-loss is lower by more than one standard error
        of the per-fold differences: where the sequence model does not help on
        held-out sequences, the automaton falls back towards its frame model
        instead of doing worse than it; with a fixed output weight, s = 1.
        The choice is ``temporal_strength_``.
    cv : int >= 2, default=3
        Folds for ``output_weight="auto"``.
    class_weight : "balanced", dict or None, default=None
        Weights of each state's samples in the counts; "balanced" gives every
        state the same total weight (the paper's equal proportion per state).
        Rows are normalised per (state, input), so weights act on the
        initial distribution and on the relative strength of pseudo-counts.
        An estimator output model is fitted without them: give it its own
        ``class_weight`` ("balanced", or a dict keyed by state code, the
        position in ``classes_``: it is fitted on the codes); its scaled
        likelihoods are then divided by the prior it was trained under.
    initial_state : {"frequency", "uniform", "start"} or array-like, default="frequency"
        P(z_0): weighted state frequencies, uniform, the (Laplace-smoothed)
        first states of the training sequences, or given probabilities.
    n_jobs : int, default=None
        Threads over the sequences of one batch call (:meth:`predict_proba`,
        :meth:`filter`, :meth:`predict_proba_smoothed`,
        :meth:`predict_viterbi` and what calls them): each thread runs the
        compiled kernel on its own run of whole sequences, so the results
        are those of one thread. ``None``: 1, ``-1``: all cores. One
        sequence, or a batch of fewer than about 40,000 steps, runs in one
        thread whatever ``n_jobs`` says. In :meth:`fit`, the held-out folds
        of the ``"auto"`` choices of a counting output model (``"joint"``,
        ``"independent"``) are identified and scored on as many threads, with
        the same choices; the fold models of an estimator output model (and
        the model of all rows) are refitted on as many joblib processes, whose
        warnings are raised again in the calling process.
    unlabelled : label or None, default=None
        The value of y that marks a step nobody labelled: ``-1`` as in
        :mod:`sklearn.semi_supervised`, or a string such as ``"?"`` among
        string labels. Whole sequences and stretches inside labelled ones
        may be unlabelled; the marker is never a class (a marker among the
        ``classes`` of :meth:`partial_fit` is refused). ``None``: every value
        of y is a class (-1 included, as in any scikit-learn classifier).
        Give the same value to an :class:`~skautomata.OptimisedQuantiser`
        before the automaton. Labelled steps of a single class give a model
        of that one state (every step, unlabelled ones too, gets it), with a
        warning.
    unlabelled_weight : float in [0, 1] or "auto", default="auto"
        Only when ``y`` holds unlabelled steps: the weight of their evidence
        in the counts. The automaton
        is identified by EM: the expected counts of the unlabelled steps
        (forward-backward over each sequence, labelled steps clamped to
        their state) times this weight are added to the counts of the
        labelled steps, and counted again until the log-likelihood settles.
        ``0`` ignores the unlabelled steps (the automaton of the labelled
        ones). ``"auto"``: chosen from ``UNLABELLED_WEIGHT_GRID`` (0, 0.25,
        1) on held-out labelled sequences (``cv`` folds of whole sequences
        with a labelled step, each fold's EM run without its sequences). The
        rule: 0 is kept unless the weight of least held-out log-loss is
        clearly better in both held-out log-loss and held-out accuracy of the
        causal observer, each by more than one standard error of the per-fold
        differences; unlabelled steps that do not clearly help are ignored.
        A weight other than 0 is only ever chosen on sequences held out
        whole: with fewer than ``cv`` sequences holding a labelled step, the
        held-out steps could only be pieces of the sequences the fold models
        train on, whose labelled-only models miss the states of the piece
        held out, so 0 is kept without scoring the others (no EM runs; the
        fit is the labelled-only one); give a number to use the unlabelled
        steps anyway, or a smaller ``cv``. The choice is
        ``unlabelled_weight_``.
    max_iter : int >= 1, default=50
        EM iterations at most (a :class:`~sklearn.exceptions.ConvergenceWarning`
        when reached).
    tol : float >= 0, default=1e-5
        EM stops when log P(outputs, labelled states) of all training
        sequences, per training step, gains less than this in an iteration.
    cv_scores : bool, default=False
        With ``output_weight="auto"``, also score every fold of the choices
        at the settings chosen without it (``cv_log_loss_``,
        ``cv_accuracy_``), a nested cross-validation: the choices are made
        again for each fold on the other folds, with that fold left out of
        their training parts too. It costs a causal filter of the held-out
        steps per fold and, for an output model that is refitted rather
        than counted, one more fit per pair of folds.
        :class:`~skautomata.model_selection.SequenceModelSelector` sets it on
        its copies of a candidate.

    Attributes
    ----------
    classes_ : ndarray of shape (n_states,)
        The states, sorted.
    input_columns_, output_columns_ : ndarray of int
        Column indices of inputs and outputs in X.
    n_inputs_ : int
        Number of input values M.
    input_radices_ : ndarray of int
        Range of each input column.
    transition_matrix_ : ndarray of shape (n_inputs, n_states, n_states)
        P(z' | z, v) as identified, the marginal of L over w at temporal
        strength 1 (the observer uses s T + (1 - s) P(z_0), see
        ``temporal_strength``).
    temporal_strength_ : float
        The temporal strength s in use.
    temporal_strength_grid_, temporal_strength_log_loss_ : ndarray
        With both ``"auto"``: the strengths tried and the least held-out
        log-loss at each.
    emission_floor_ : float
        Classifier output models: the emission floor in use.
    emission_floor_grid_, emission_floor_log_loss_ : ndarray
        Classifier output models with ``floor="auto"`` and
        ``output_weight="auto"``: the floors tried and the mean held-out
        log-loss of every (floor, weight).
    initial_distribution_ : ndarray of shape (n_states,)
        P(z_0) (a copy: changing it does not change the model).
    output_weight_ : float
        The output weight in use.
    output_weight_grid_, output_weight_log_loss_ : ndarray
        With ``output_weight="auto"``: the candidates and their mean held-out
        log-loss (at the chosen ``joint_smoothing_``).
    cv_log_loss_, cv_accuracy_ : ndarray of shape (cv,)
        With ``cv_scores=True``, ``output_weight="auto"`` and every step
        labelled: the causal
        observer's mean log-loss and accuracy on every held-out step of each
        fold of the choices, the fold's model identified on the other folds
        and set to the choices the same rule makes on the other folds with
        the fold left out of every training part: the choices the automaton
        fitted on the other folds alone would make, so that neither a row of
        the fold nor its loss reaches the settings it is scored at (NaN for
        every fold when some fold could not be scored, and with ``cv=2``,
        which leaves no inner fold).
        :class:`~skautomata.model_selection.SequenceModelSelector` reads them
        instead of fitting the candidate again on every fold.
    joint_smoothing_ : float
        Joint model: the back-off strength in use (``inf``: the factorised
        model alone).
    joint_smoothing_grid_, joint_smoothing_log_loss_ : ndarray
        Joint model with both ``"auto"``: the strengths tried and the mean
        held-out log-loss of every (strength, weight), shape
        ``(len(joint_smoothing_grid_), len(output_weight_grid_))``.
    output_values_ : list of ndarray
        Quantised models: per output column, the values seen in training.
    emission_probabilities_ : list of ndarray of shape (n_values + 1, n_states)
        Quantised models: P(w_j | z) per output column (the back-off of the
        joint model); last row = a value not seen in training.
    output_symbols_ : ndarray of shape (n_symbols, n_outputs)
        Joint model: the output tuples seen in training, symbol by symbol.
    symbol_probabilities_ : ndarray of shape (n_symbols, n_states)
        Joint model: the backed-off P(w | z) of each seen tuple.
    output_estimator_ : estimator or list of estimators
        Estimator output models: the fitted classifier, or one fitted
        density per state (``None`` for a state without rows).
    behaviour_ : BehaviouralModel
        The identified L in the form the compiled kernels use.
    unlabelled_weight_ : float
        The weight of the unlabelled steps' evidence in use (0 for labelled data).
    unlabelled_weight_grid_, unlabelled_weight_log_loss_ : ndarray
        With unlabelled steps and ``unlabelled_weight="auto"``: the weights
        tried and the least held-out log-loss at each (NaN for a weight not
        scored: every weight but 0 with fewer labelled sequences than ``cv``).
    unlabelled_weight_accuracy_ : ndarray of shape (2,)
        When a weight above 0 was clearly better in held-out log-loss: the
        held-out accuracy of weight 0 and of that weight (it is used only if
        clearly more accurate).
    n_iter_ : int
        Identifications made: 1 for labelled data, one more per EM iteration.
    em_log_likelihood_ : ndarray
        With unlabelled steps: log P(outputs, labelled states) of all
        training sequences (the labelled steps clamped) before each M-step,
        EM's objective (like hmmlearn's ``monitor_.history``).
    converged_ : bool
        With unlabelled steps: whether EM met ``tol`` before ``max_iter``.
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Defined when X has string column names.

    See Also
    --------
    skautomata.quantisation.OptimisedQuantiser : turns continuous signals into levels.

    Notes
    -----
    Sequences are given per sample: ``sequence_ids`` (same length as X) on
    fit and on every inference method; without it X is one sequence in row
    order. Transitions are counted only inside a sequence. Through
    Pipeline / GridSearchCV / cross_validate the ids travel by metadata
    routing (``set_fit_request(sequence_ids=True)`` and the same for
    ``score``/``predict``/``predict_proba``); string scorers call
    ``predict(X)`` without metadata, so a test fold is then one sequence in
    row order.

    Recovery from impossible observations: if no predicted state can produce
    an observation, the observer restarts from ``initial_distribution_`` and
    corrects with that observation; if no state at all can produce it, the
    observation is ignored (belief propagated by ``transition_matrix_``).
    Either way an :class:`ImpossibleObservationWarning` is issued and
    :meth:`filter` reports the rows.

    Examples
    --------
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> X, y = make_quantisation_demo(2000, random_state=0)
    >>> model = make_pipeline(OptimisedQuantiser(),
    ...                       StochasticAutomatonClassifier(output_model="independent"))
    >>> model.fit(X[:1000], y[:1000]).score(X[1000:], y[1000:]) > 0.9
    True
    >>> model.predict_proba(X[1000:1003]).shape
    (3, 3)

    Over a classifier's posteriors, on the raw signals, with the output
    weight chosen by cross-validation:

    >>> from sklearn.linear_model import LogisticRegression
    >>> over_lr = StochasticAutomatonClassifier(output_model=LogisticRegression(),
    ...                                         output_weight="auto")
    >>> over_lr.fit(X[:1000], y[:1000]).score(X[1000:], y[1000:]) > 0.9
    True
    """

    # With metadata routing on, sequence ids reach every method of the automaton without a
    # set_*_request call: a sequence model is never meant to see a fold as one sequence.
    __metadata_request__fit = {"sequence_ids": True}
    __metadata_request__predict = {"sequence_ids": True}
    __metadata_request__predict_proba = {"sequence_ids": True}
    __metadata_request__predict_log_proba = {"sequence_ids": True}
    __metadata_request__score = {"sequence_ids": True}

    _parameter_constraints: dict = {
        "input_features": ["array-like", None],
        # a string is an output model's registered name (checked when it is made)
        "output_model": [str, OutputModel, HasMethods(["fit", "predict_proba"]),
                         HasMethods(["fit", "score_samples"])],
        "transition_mask": ["array-like", None],
        "transition_bias": [Interval(Real, 0, None, closed="left")],
        "output_weight": [Interval(Real, 0, None, closed="neither"), StrOptions({"auto"})],
        "temporal_strength": [Interval(Real, 0, 1, closed="both"), StrOptions({"auto"})],
        "cv": [Interval(Integral, 2, None, closed="left")],
        "class_weight": [StrOptions({"balanced"}), dict, None],
        "initial_state": [StrOptions({"frequency", "uniform", "start"}), "array-like"],
        # joblib's convention: 1, 2, ... threads, -1 all cores, -2 all but one; never 0
        "n_jobs": [Interval(Integral, 1, None, closed="left"),
                   Interval(Integral, None, -1, closed="right"), None],
        "unlabelled_weight": [Interval(Real, 0, 1, closed="both"), StrOptions({"auto"})],
        "max_iter": [Interval(Integral, 1, None, closed="left")],
        "tol": [Interval(Real, 0, None, closed="left")],
        "cv_scores": ["boolean"],
        "unlabelled": "no_validation",
    }

    def __init__(self, *, input_features=None, output_model="joint", transition_mask=None,
                 transition_bias=1.0, output_weight="auto", temporal_strength="auto", cv=3,
                 class_weight=None, initial_state="frequency", n_jobs=None,
                 unlabelled=None, unlabelled_weight="auto", max_iter=50, tol=1e-5,
                 cv_scores=False):
        self.input_features = input_features
        self.output_model = output_model
        self.transition_mask = transition_mask
        self.transition_bias = transition_bias
        self.output_weight = output_weight
        self.temporal_strength = temporal_strength
        self.cv = cv
        self.class_weight = class_weight
        self.initial_state = initial_state
        self.unlabelled = unlabelled
        self.unlabelled_weight = unlabelled_weight
        self.max_iter = max_iter
        self.tol = tol
        self.cv_scores = cv_scores
        self.n_jobs = n_jobs

    # ------------------------------------------------------------ validation
    def _output_spec(self) -> OutputModel:
        """A new, unfitted output model from the parameters."""
        return make_output_model(self.output_model)

    def _check_parameters(self):
        if not np.isfinite(self.transition_bias):
            raise ValueError(f"transition_bias must be finite, got {self.transition_bias!r}")
        if not isinstance(self.output_weight, str) and not np.isfinite(self.output_weight):
            raise ValueError(f"output_weight must be finite or 'auto', got {self.output_weight!r}")

    # ------------------------------------------------------------------ fit
    @keeps_previous_fit
    @fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sequence_ids=None):
        """Identify L by frequency counts inside each labelled sequence.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Integer-coded outputs (and inputs, see ``input_features``); raw
            signals when ``output_model`` is an estimator.
        y : array-like of shape (n_samples,)
            State labels; a step equal to ``unlabelled`` (when set) is
            unlabelled (see ``unlabelled_weight``).
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of each row; rows of one sequence are taken in row order.
            ``None``: X is one sequence.

        Returns
        -------
        self : StochasticAutomatonClassifier

        Raises
        ------
        ValueError
            When every step is unlabelled: nothing anchors the states; when y
            mixes string and number labels ("Mix of label input types", as
            scikit-learn's ``unique_labels``).

        Warns
        -----
        UserWarning
            When the labelled steps hold a single class: the automaton has one
            state, given to every step with probability 1.
        """
        return self._identify_chosen(self._cross_fit(X, y, sequence_ids))

    @fit_context(prefer_skip_nested_validation=True)
    def _fit_until_final_model(self, X, y, sequence_ids=None):
        """:meth:`fit` without its final model: the choices and the fold scores
        (``cv_scores``) are set; the returned function makes the final model (for a
        refitted output model, its fit on all rows) and returns the fitted automaton, for
        a caller that needs it only if it chooses this automaton."""
        cross_fit = self._cross_fit(X, y, sequence_ids, full_refit_now=False)
        return lambda: self._identify_chosen(cross_fit)

    def _cross_fit(self, X, y, sequence_ids, full_refit_now=True):
        """Everything of :meth:`fit` before its final model: the checks, the steps and, for
        ``"auto"``, the fold models, the choices and (``cv_scores``) the nested fold scores.

        Returns what :meth:`_identify_chosen` needs to identify the final model, or None when
        the fit is complete (partial labels: EM's model is the final one).
        ``full_refit_now=False``: a refitted output model's fit on all rows is left to
        :meth:`_identify_chosen` (for a caller that may not need the final model), where
        otherwise it runs with the fold models' refits (in parallel with ``n_jobs``).
        """
        self._check_parameters()
        spec = self._output_spec()
        check_label_types(y, self.unlabelled)
        X, y, layout = self._training_rows(X, y, sequence_ids, spec, reset=True)
        check_unlabelled_marker(y, self.unlabelled)
        unlabelled = unlabelled_labels(y, self.unlabelled)
        if unlabelled.all():
            raise ValueError(f"every step of y is unlabelled ({self.unlabelled!r}): nothing "
                             "anchors the states; label at least part of one sequence")
        try:
            check_class_labels(y[~unlabelled])
            self.classes_, labels = np.unique(y[~unlabelled], return_inverse=True)
        except TypeError as exc:
            raise ValueError("y must hold labels of one comparable type (all numbers or "
                             f"all strings), not a mix: {exc}") from exc
        warn_one_class(self.classes_, "the labelled steps of y hold" if unlabelled.any() else
                       "y holds", _ONE_STATE)
        y_code = np.full(len(y), -1, dtype=np.int64)
        y_code[~unlabelled] = labels.ravel()
        n_states = len(self.classes_)
        self.input_columns_, self.output_columns_ = self._resolve_columns()
        self._set_input_ranges(X, n_states, spec.takes_levels)
        steps = LabelledSteps(Z=y_code, V=self._encode_inputs(X, spec.takes_levels),
                              starts=layout.starts,
                              weight=self._sample_weights(np.bincount(y_code[~unlabelled],
                                                                      minlength=n_states)),
                              mask=self._mask(self.n_inputs_, n_states))
        outputs = self._outputs(X)

        self._forget_published()
        if unlabelled.any():
            self._fit_partially_labelled(spec, outputs, steps, X, layout)
            return None
        self.n_iter_, self.unlabelled_weight_ = 1, 0.0
        if self.output_weight == "auto":
            folds = FoldModels(spec, outputs, steps, self.cv,
                               transition_bias=self.transition_bias,
                               initial_state=self.initial_state).refit_all(
                                   self.n_jobs, pairs=self.cv_scores, full=full_refit_now)
            scoring = {"candidates": tuning_grid(spec), "output_weight": "auto",
                       "temporal_strength": self.temporal_strength, "n_jobs": self.n_jobs}
            scored = score_choices(folds, **scoring)
            choice = self._choose(spec, scored)
            if self.cv_scores:
                each = choices_without_each_fold(
                    scored, self.cv, lambda k: score_choices(folds, **scoring, without=k),
                    lambda s: self._choose(spec, s, publish=False))
                self.cv_log_loss_, self.cv_accuracy_ = \
                    (np.full(self.cv, np.nan), np.full(self.cv, np.nan)) if each is None \
                    else held_out_scores(folds, each)[:2]
            counts = folds.full_counts()
            refitted = folds.full_model()
        else:
            choice = self._fixed_choice()
            counts, refitted = count_steps(spec, outputs, steps), None
        self._tail = self._last_rows(X, y_code, layout)
        return spec, outputs, steps, choice, counts, refitted

    def _identify_chosen(self, cross_fit):
        """The final model of :meth:`fit` from :meth:`_cross_fit`'s result: the counts of all
        steps at the chosen settings, or the output model refitted on all rows."""
        if cross_fit is None:
            return self
        spec, outputs, steps, choice, counts, refitted = cross_fit
        self._counts, self._tuning = counts, choice.candidate
        weight, strength = choice.weight, choice.strength
        options = {"transition_bias": self.transition_bias, "initial_state": self.initial_state}
        if counts is not None:  # the kernel is made once, at the chosen weight
            behaviour = identify_counts(clone(spec), counts, steps.weight, steps.mask, **options,
                                        kernel=False)
        else:
            behaviour = refitted if refitted is not None else \
                identify(clone(spec), outputs, steps, **options)
        self._set_behaviour(behaviour, weight, strength)
        return self

    @keeps_previous_fit
    def partial_fit(self, X, y, sequence_ids=None, classes=None):
        """Add the counts of more labelled sequences to the automaton's.

        The counting output models (``"joint"``, ``"independent"``) are
        identified from counts, which add up: after ``partial_fit`` on
        batches the model equals one :meth:`fit` on all of them at a fixed
        ``output_weight`` (a robot's new tour, or logs that do not fit in
        memory at once). A sequence id of the previous call (or of the
        :meth:`fit` before) continues that sequence: the transition from its
        last step to the first step of the new batch is counted and the
        sequence does not start again. Without ``sequence_ids``, each batch
        continues the one sequence of the previous call, as if the batches
        were concatenated.

        The choices of ``"auto"`` (output weight, temporal strength, the
        joint back-off) need held-out sequences, which a batch does not
        have: ``partial_fit`` keeps those the last :meth:`fit` chose, and a
        model started by ``partial_fit`` uses the paper's automaton (output
        weight 1, temporal strength 1, back-off strength 1) where the
        parameter is ``"auto"``. Refit with :meth:`fit` on a sample to choose
        them again.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Integer-coded outputs and inputs, as in :meth:`fit`.
        y : array-like of shape (n_samples,)
            State labels, all in ``classes``.
        sequence_ids : array-like of shape (n_samples,), default=None
            Sequence of each row (see above for ids met before).
        classes : array-like of shape (n_classes,), default=None
            Every state label, required on the first call (the states of later
            batches cannot be added); ignored, if equal, afterwards.

        Returns
        -------
        self : StochasticAutomatonClassifier

        Raises
        ------
        ValueError
            Without ``classes`` on the first call, with a label not in it, with
            an unlabelled step (``fit`` learns from those), with
            an input value outside the first call's range, or for an output
            model that is not identified from counts (an estimator); when
            ``classes`` hold the ``unlabelled`` marker (naming both), or y or
            ``classes`` mix string and number labels.

        Warns
        -----
        UserWarning
            When ``classes`` hold a single class (later batches cannot add one).

        Examples
        --------
        >>> import numpy as np
        >>> from skautomata import StochasticAutomatonClassifier
        >>> X = np.array([[0], [0], [1], [1], [0], [1]])
        >>> y = np.array([0, 0, 1, 1, 0, 1])
        >>> model = StochasticAutomatonClassifier(output_weight=1.0)
        >>> model = model.partial_fit(X[:3], y[:3], classes=[0, 1]).partial_fit(X[3:], y[3:])
        >>> whole = StochasticAutomatonClassifier(output_weight=1.0).fit(X, y)
        >>> bool(np.allclose(model.transition_matrix_, whole.transition_matrix_))
        True
        """
        check_label_types(y)
        if classes is not None:
            check_label_types(classes, name="classes")
            check_marker_not_a_class(classes, self.unlabelled)
        first = self.__dict__.get("_counts") is None
        spec = self._output_spec()
        if first:
            self._check_parameters()
            if classes is None:
                raise ValueError("classes must be given on the first call to partial_fit "
                                 "(every state label, as later batches cannot add states)")
            X, y, layout = self._training_rows(X, y, sequence_ids, spec, reset=True)
            self.classes_ = self._classes_of(classes)
            warn_one_class(self.classes_, "classes holds", _ONE_STATE + " (later batches "
                           "cannot add a class)")
            self.input_columns_, self.output_columns_ = self._resolve_columns()
            self._set_input_ranges(X, len(self.classes_), spec.takes_levels)
            self._forget_published()
        else:
            if classes is not None and not np.array_equal(self._classes_of(classes),
                                                          self.classes_):
                raise ValueError(f"classes {list(classes)!r} differ from those of the first "
                                 f"call, {self.classes_.tolist()!r}")
            X, y, layout = self._training_rows(X, y, sequence_ids, spec, reset=False)
        n_states = len(self.classes_)
        y_code = self._label_codes(y)
        mask = self._mask(self.n_inputs_, n_states)
        counts = self._continued_counts(spec, X, y_code, layout, mask,
                                        self.__dict__.get("_tail"))
        if counts is None:
            raise ValueError(f"partial_fit needs an output model identified from counts "
                             f"('joint', 'independent'); {type(spec).__name__} is refitted "
                             "on all rows: use fit")
        self._tail = self._last_rows(X, y_code, layout)
        return self._use_counts(spec, counts if first else self._counts + counts, mask)

    def _use_counts(self, spec, total, mask):
        """Identify the automaton of these total counts, at the output weight, temporal
        strength and back-off of the last fit (the paper's where none chose them)."""
        self._counts = total
        weight = (self.output_weight_ if "output_weight_" in self.__dict__ else 1.0) \
            if self.output_weight == "auto" else float(self.output_weight)
        strength = self.temporal_strength
        if strength == "auto":
            strength = self.__dict__.get("temporal_strength_", 1.0)
        behaviour = identify_counts(clone(spec), total, self._sample_weights(total.state), mask,
                                    transition_bias=self.transition_bias,
                                    initial_state=self.initial_state, kernel=False)
        self._set_behaviour(behaviour, weight, float(strength))
        return self

    def _set_behaviour(self, behaviour, weight, strength):
        """Make an identified automaton this one's, at the chosen tuning, temporal strength
        and output weight, and publish its attributes."""
        if self.__dict__.get("_tuning") is not None:
            behaviour.output_model.set_tuning(self._tuning)
        self.behaviour_ = behaviour.set_temporal_strength(strength, output_weight=weight)
        self.output_weight_ = float(weight)
        self.temporal_strength_ = float(strength)
        self._publish_model()

    def _fit_partially_labelled(self, spec, outputs, steps, X, layout):
        """EM over the unlabelled steps, the weight of their evidence chosen on held-out
        labelled sequences (the labelled-only automaton unless another is clearly better in
        held-out log-loss and accuracy; the labelled-only automaton, without running EM,
        when fewer than ``cv`` sequences hold labels)."""
        data = PartialLabels(Z=steps.Z, V=steps.V, starts=steps.starts, weight=steps.weight,
                             mask=steps.mask, outputs=outputs)
        em = PartialLabelEM(spec, data, transition_bias=self.transition_bias,
                            initial_state=self.initial_state, max_iter=self.max_iter,
                            tol=self.tol)
        auto_weight = self.output_weight == "auto"
        alphas = UNLABELLED_WEIGHT_GRID if self.unlabelled_weight == "auto" else \
            (float(self.unlabelled_weight),)
        # a weight other than 0 is chosen only on held-out whole sequences: with fewer
        # labelled sequences than folds, the others are not scored (no EM runs for them)
        n_labelled = data.labelled_sequences()
        whole_sequences = data.folds_hold_out_whole_sequences(self.cv)
        if len(alphas) > 1 and not whole_sequences:
            warn(
                f"unlabelled_weight='auto' ignores the unlabelled steps: only "
                f"{n_labelled} sequence(s) hold labels, fewer than cv={self.cv}, "
                "so none can be held out whole to check that the unlabelled steps help; give "
                "unlabelled_weight a number to use them anyway, or a smaller cv",
                UserWarning)
        scored, folds = [], []
        if auto_weight or len(alphas) > 1:
            for alpha in alphas:
                if len(alphas) > 1 and alpha != 0 and not whole_sequences:
                    scored.append(None)
                    folds.append(None)
                    continue
                folds.append(PartialLabelFolds(em, self.cv, alpha))
                scored.append(score_choices(
                    folds[-1], candidates=tuning_grid(spec),
                    output_weight=self.output_weight, temporal_strength=self.temporal_strength,
                    n_jobs=self.n_jobs))
        best = 0
        if len(alphas) > 1:
            choices = [None if s is None else self._choose(spec, s, publish=False)
                       if auto_weight else self._fixed_choice() for s in scored]
            best, published = choose_unlabelled_weight(
                scored, alphas, accuracy=lambda i: folds[i].held_out_accuracy(choices[i]),
                whole_sequences=whole_sequences)
            self.__dict__.update(published)
        alpha = alphas[best]
        choice = self._choose(spec, scored[best]) if auto_weight else self._fixed_choice()
        result = em.fit(alpha)
        self.unlabelled_weight_ = float(alpha)
        self.n_iter_ = result.n_iter + 1
        self.em_log_likelihood_ = np.array(result.log_likelihood)
        self.converged_ = bool(result.converged)
        self._counts, self._tuning = result.counts, choice.candidate
        self._tail = self._last_rows(X, steps.Z, layout)
        self._set_behaviour(result.behaviour, choice.weight, choice.strength)
        return self

    def _choose(self, spec, scored, publish=True):
        """The held-out choices of ``"auto"`` from their scores, their tables published
        (``publish``)."""
        tunable = isinstance(spec, TunableOutputModel)
        with warnings.catch_warnings():
            if not publish:  # the choice made for the model warns once, when published
                warnings.simplefilter("ignore", UserWarning)
            choice = choose(scored, candidates=tuning_grid(spec),
                            reference=spec.tuning_reference if tunable else None,
                            tuning_name=spec.tuning_name if tunable else None,
                            temporal_strength=self.temporal_strength)
        if publish:
            self.__dict__.update(choice.published)
        return choice

    def _fixed_choice(self):
        """The choice with a fixed output weight: that weight, s = 1 for ``"auto"``."""
        strength = self.temporal_strength
        return Choice(float(self.output_weight), 1.0 if strength == "auto" else float(strength))

    def _forget_published(self):
        """Drop the attributes a previous fit published."""
        previous = self.__dict__.get("behaviour_")
        names = [] if previous is None else list(previous.output_model.fitted_attributes())
        names += [f"{name}_{suffix}" for name in self._tuning_names()
                  for suffix in ("grid_", "log_loss_")]
        names += ["temporal_strength_grid_", "temporal_strength_log_loss_",
                  "output_weight_grid_", "output_weight_log_loss_", "unlabelled_weight_grid_",
                  "unlabelled_weight_log_loss_", "unlabelled_weight_accuracy_",
                  "em_log_likelihood_", "converged_", "cv_log_loss_", "cv_accuracy_"]
        for name in names:
            self.__dict__.pop(name, None)

    @staticmethod
    def _tuning_names():
        """The published names of every tunable output model's choice."""
        names = set()
        for name in registered_names():
            cls = output_model_class(name)
            if issubclass(cls, TunableOutputModel):
                names.add(cls.tuning_name)
        return sorted(names)

    def _publish_model(self):
        model = self.behaviour_
        self.transition_matrix_ = model.identified_transition().copy()
        self.initial_distribution_ = model.initial.copy()
        for name, value in model.output_model.fitted_attributes().items():
            setattr(self, name, value)
        # plain lists for the online observer's per-row path
        self._input_list = [int(j) for j in self.input_columns_]
        self._output_list = [int(j) for j in self.output_columns_]
        self._radix_list = [int(r) for r in self.input_radices_]

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        spec = self._output_spec()
        if spec.takes_levels:
            tags.input_tags.categorical = True
        else:
            tags.input_tags.allow_nan = spec.allows_nan()
        tags.target_tags.required = True
        return tags
