"""Property-based hunting (hypothesis): random models, masks, inputs, layouts and parameters.

Whatever the model and the data, the observer gives finite beliefs in [0, 1]
that sum to one, every recovery row is flagged and warned about, the
smoother and Viterbi stay defined, and a refused input is a ValueError whose
message names the problem.
"""

import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from skautomata import ImpossibleObservationWarning, StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel, JointOutputModel
from skautomata._core.kernels import forward_filter, viterbi


@st.composite
def problems(draw):
    n_states = draw(st.integers(2, 3))
    n_outputs = draw(st.integers(1, 2))
    n_levels = draw(st.integers(2, 4))
    n_inputs = draw(st.integers(0, 2))
    n = draw(st.integers(6, 60))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    y = rng.integers(0, n_states, size=n)
    y[:n_states] = np.arange(n_states)  # every state present
    outputs = rng.integers(0, n_levels, size=(n, n_outputs))
    columns = [outputs]
    if n_inputs:
        columns.insert(0, rng.integers(0, n_inputs, size=(n, 1)))
    X = np.hstack(columns)
    ids = rng.integers(0, draw(st.integers(1, 4)), size=n)  # interleaved sequences
    mask = None
    if draw(st.booleans()):
        shape = (n_states, n_states) if not n_inputs or draw(st.booleans()) else \
            (n_inputs, n_states, n_states)
        mask = rng.random(shape) < draw(st.sampled_from([0.3, 0.7, 1.0]))
    pseudocount = draw(st.sampled_from([0.0, 1e-300, 1.0]))
    smoothing = draw(st.sampled_from([0.0, 1e-300, 1.0, 10.0]))
    output_model = draw(st.sampled_from([JointOutputModel(pseudocount, smoothing),
                                         IndependentOutputModel(pseudocount)]))
    params = dict(
        output_model=output_model,
        transition_bias=draw(st.sampled_from([0.0, 1e-300, 1e-3, 1.0])),
        output_weight=draw(st.sampled_from([0.05, 1.0, 1.4, "auto"])),
        initial_state=draw(st.sampled_from(["frequency", "uniform", "start"])),
        class_weight=draw(st.sampled_from([None, "balanced"])),
        input_features=[0] if n_inputs else None,
        transition_mask=mask,
    )
    n_test = draw(st.integers(1, 40))
    X_test = rng.integers(0, n_levels + 2, size=(n_test, X.shape[1]))  # unseen values too
    if n_inputs:
        X_test[:, 0] = rng.integers(0, n_inputs, size=n_test)
    test_ids = rng.integers(0, draw(st.integers(1, 3)), size=n_test)
    return X, y, ids, params, X_test, test_ids


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_beliefs_stay_probabilities_whatever_the_model(problem):
    X, y, ids, params, X_test, test_ids = problem
    clf = StochasticAutomatonClassifier(**params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            clf.fit(X, y, sequence_ids=ids)
        except ValueError as exc:  # e.g. a mask that leaves a state without successor
            assert "transition_mask" in str(exc) or "input" in str(exc), str(exc)
            return
    if clf.input_columns_.size:
        X_test[:, 0] = np.minimum(X_test[:, 0], clf.input_radices_[0] - 1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = clf.filter(X_test, sequence_ids=test_ids)
    proba = result.proba
    assert np.all(np.isfinite(proba))
    assert np.all((proba >= 0) & (proba <= 1))
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-9)
    np.testing.assert_array_equal(result.recovered, result.mode > 0)
    warned = any(issubclass(w.category, ImpossibleObservationWarning) for w in caught)
    assert warned == bool(result.recovered.any())
    assert not np.isnan(result.log_likelihood).any()
    assert np.all(np.isneginf(result.log_likelihood[result.recovered]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        smoothed = clf.predict_proba_smoothed(X_test, sequence_ids=test_ids)
        path = clf.predict_viterbi(X_test, sequence_ids=test_ids)
    assert np.all(np.isfinite(smoothed))
    np.testing.assert_allclose(smoothed.sum(axis=1), 1.0, atol=1e-9)
    assert set(path) <= set(clf.classes_)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_viterbi_finds_the_filters_recovery_steps(problem):
    """Viterbi detects impossible steps on its own path scores: the same steps as the filter."""
    X, y, ids, params, X_test, test_ids = problem
    # strengths of 1e-300 put path scores at the edge of underflow, where the two may differ
    assume(1e-300 not in (params["transition_bias"],
                          *params["output_model"].get_params().values()))
    clf = StochasticAutomatonClassifier(**params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            clf.fit(X, y, sequence_ids=ids)
        except ValueError:
            return
        if clf.input_columns_.size:
            X_test[:, 0] = np.minimum(X_test[:, 0], clf.input_radices_[0] - 1)
        frame, V, layout = clf._prepare(X_test, test_ids)
        _, _, _, filter_mode, _ = forward_filter(frame.W, V, layout.starts, frame.O,
                                                 clf.behaviour_.kernel)
        _, _, viterbi_mode = viterbi(frame.W, V, layout.starts, frame.O, clf.behaviour_.kernel)
    np.testing.assert_array_equal(viterbi_mode, filter_mode)


@settings(max_examples=30, deadline=None)
@given(st.sampled_from([np.nan, np.inf, -1.0, 0.5, 1e20, "a"]),
       st.sampled_from(["output", "input"]))
def test_bad_values_are_refused_with_the_row_named(bad, where):
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.integers(0, 2, 50), rng.integers(0, 3, 50)]).astype(object)
    y = rng.integers(0, 2, 50)
    clf = StochasticAutomatonClassifier(input_features=[0]).fit(X.astype(int), y)
    X_bad = X[:10].copy()
    X_bad[4, 0 if where == "input" else 1] = bad
    try:
        clf.predict_proba(X_bad)
    except ValueError as exc:
        message = str(exc)
        assert "4" in message or "NaN" in message or "infinity" in message or \
            "could not convert" in message, message
    else:  # only a valid (if unseen) output level may pass
        assert where == "output" and bad == -1.0
