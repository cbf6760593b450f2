"""explain(): the terms of the causal log-posterior against a plain NumPy forward filter."""

import pickle
import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.linear_model import LogisticRegression
from sklearn.mixture import GaussianMixture
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.automaton import ImpossibleObservationWarning, IndependentOutputModel, \
    JointOutputModel
from skautomata.inference import explain
from skautomata.model_selection import SequenceModelSelector

N_STATES = 3
TOL = 1e-12


def _tours(n_tours=4, length=120, seed=0, levels=True):
    """Markov tours with a motion input (0 keeps the state) and two output columns."""
    rng = np.random.default_rng(seed)
    rows, ids = [], []
    for tour in range(n_tours):
        z = rng.integers(N_STATES)
        for _ in range(length):
            moving = int(rng.random() < 0.7)
            a = z if rng.random() < 0.7 else rng.integers(N_STATES)
            b = (z + 1) % N_STATES if rng.random() < 0.6 else rng.integers(N_STATES)
            rows.append((a, b, moving, z))
            if moving and rng.random() < 0.15:    # the input at k drives k -> k + 1
                z = 1 if z == 0 else (z + rng.choice([1, 2])) % N_STATES   # never 0 -> 2
            ids.append(tour)
    data = np.array(rows, dtype=float)
    X = data[:, :3].copy()
    if not levels:
        X[:, :2] += rng.normal(scale=0.4, size=(len(X), 2))
    return X, data[:, 3].astype(int), np.array(ids)


def _interleave(X, y, ids, seed=1):
    """The rows of all tours shuffled together, each tour keeping its own row order."""
    order = np.random.default_rng(seed).permutation(len(ids))
    out = np.empty_like(order)
    for tour in np.unique(ids):
        places = np.sort(np.flatnonzero(ids[order] == tour))
        out[places] = np.flatnonzero(ids == tour)
    return X[out], y[out], ids[out]


def _mask():
    still = np.eye(N_STATES, dtype=bool)
    moving = np.ones((N_STATES, N_STATES), dtype=bool)
    moving[0, 2] = False
    return np.stack([still, moving])


def _step_matrices(model, X, dense):
    """L(z, z') of every row at the model's output weight, from the model's tables."""
    behaviour = model.behaviour_
    g = behaviour.output_weight
    T = behaviour.transition
    outputs = X[:, model.output_columns_]
    if behaviour.output_model.takes_levels:
        outputs = outputs.astype(np.int64)
    V = X[:, model.input_columns_].astype(int).ravel() if model.input_columns_.size \
        else np.zeros(len(X), dtype=int)
    if dense:
        loglik = behaviour.output_model.log_likelihood(outputs, V)
        return np.exp(g * loglik)[:, :, None] * T[V], V
    inputs = X[:, model.input_columns_]
    return np.stack([model.behavioural_function(o, i) for o, i in zip(outputs, inputs)]), V


def reference_filter(model, X, ids, dense=True):
    """The forward filter in plain NumPy, row by row, with its log terms."""
    behaviour = model.behaviour_
    T, P0 = behaviour.transition, behaviour.initial
    L, V = _step_matrices(model, X, dense)
    n = len(X)
    filtered = np.zeros((n, N_STATES))
    predicted, output = np.zeros((n, N_STATES)), np.zeros((n, N_STATES))
    normaliser, mode = np.zeros(n), np.zeros(n, dtype=int)
    with np.errstate(divide="ignore", invalid="ignore"):
        for tour in np.unique(ids):
            rows = np.flatnonzero(ids == tour)
            pred, b_prev = P0.copy(), None
            for i, k in enumerate(rows):
                lik = L[k].sum(axis=1)
                scaled = lik / lik.max() if lik.max() > 0 else lik
                if pred @ scaled > 1e-300:
                    md = 0
                elif P0 @ scaled > 1e-300:
                    pred, md = P0.copy(), 1
                else:
                    md = 2
                mode[k] = md
                base = np.log(P0) if i == 0 or md == 1 else \
                    np.log(b_prev @ T[V[rows[i - 1]]])
                predicted[k] = base
                if md == 2:
                    filtered[k] = pred / pred.sum()
                    total = np.log(pred / pred.sum())
                    nxt = filtered[k] @ T[V[k]]
                else:
                    filtered[k] = pred * lik / (pred @ lik)
                    total = np.log(pred / pred.sum()) + np.log(lik)
                    nxt = (pred[:, None] * L[k]).sum(axis=0)
                output[k] = total - base
                peak = np.max(total[np.isfinite(total)])
                normaliser[k] = peak + np.log(np.exp(total - peak).sum())
                b_prev, pred = filtered[k], nxt / nxt.sum()
    return filtered, predicted, output, normaliser, mode


def _check_against_reference(model, X, ids, dense):
    ex = model.explain(X, ids)
    filtered, predicted, output, normaliser, mode = reference_filter(model, X, ids, dense)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImpossibleObservationWarning)
        proba = model.predict_proba(X, ids)
    positive = proba > 0
    np.testing.assert_array_equal(ex.mode, mode)
    np.testing.assert_allclose(ex.proba, proba, rtol=0, atol=0)
    np.testing.assert_allclose(proba, filtered, rtol=1e-9, atol=1e-12)
    # the terms add up to the filter's own log-posterior
    summed = ex.terms.sum(axis=1) - ex.normaliser[:, None]
    np.testing.assert_allclose(summed[positive], np.log(proba[positive]), rtol=0, atol=TOL)
    np.testing.assert_allclose(ex.log_posterior[positive], np.log(proba[positive]), atol=TOL)
    # and each term is the reference's
    np.testing.assert_allclose(ex.terms[:, 0][positive], predicted[positive], atol=1e-9)
    output_terms = ex.terms[:, 1:].sum(axis=1)
    np.testing.assert_allclose(output_terms[positive], output[positive], atol=1e-9)
    np.testing.assert_allclose(ex.normaliser, normaliser, atol=1e-9)
    rows = np.arange(len(X))
    np.testing.assert_allclose(ex.contributions.sum(axis=1), ex.margin, atol=1e-9)
    with np.errstate(divide="ignore"):
        np.testing.assert_allclose(ex.margin, np.log(proba[rows, ex.leader])
                                   - np.log(proba[rows, ex.runner_up]), atol=1e-9)
    return ex


OPTIONS = dict(input_features=[2], transition_mask=_mask(), temporal_strength=0.5,
               output_weight=0.7)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_terms_add_up_for_the_counting_models(output_model):
    X, y, ids = _interleave(*_tours())
    model = StochasticAutomatonClassifier(output_model=output_model, **OPTIONS).fit(X, y, ids)
    X_test, _, ids_test = _interleave(*_tours(3, 90, seed=5), seed=2)
    ex = _check_against_reference(model, X_test, ids_test, dense=output_model != "joint")
    assert ex.output_weight == pytest.approx(0.7)
    if output_model == "independent":
        assert ex.term_names == ["transitions", "x0", "x1"] and ex.per_signal
        assert ex.backed_off is None and not ex.context.any()
        # one term per signal: g log P(w_j | z')
        np.testing.assert_allclose(ex.signal_terms, 0.7 * np.log(ex.signal_likelihood))
    else:
        assert ex.term_names == ["transitions", "outputs"] and not ex.per_signal
        assert ex.backed_off.dtype == bool
        assert np.abs(ex.context).max() > 1e-6      # Q depends on the next state


def test_backed_off_flags_the_tuples_never_seen():
    X, y, ids = _tours()
    model = StochasticAutomatonClassifier(output_model="joint", **OPTIONS).fit(X, y, ids)
    seen = {tuple(row) for row in X[:, :2].astype(int)}
    X_test = X[:6].copy()
    X_test[2, :2] = [7, 9]
    ex = model.explain(X_test)
    expected = [tuple(row) not in seen for row in X_test[:, :2].astype(int)]
    assert ex.backed_off.tolist() == expected and ex.backed_off[2]


def test_the_back_off_rows_read_off_the_frame_are_the_models_own():
    X, y, ids = _tours()
    model = StochasticAutomatonClassifier(output_model="joint", **OPTIONS).fit(X, y, ids)
    X_test = X[:40].copy()
    X_test[::3, :2] = [[7, 9], [8, 0], [9, 9], [7, 1], [8, 8], [6, 2], [9, 0]] * 2
    outputs = X_test[:, model.output_columns_].astype(np.int64)
    V = X_test[:, model.input_columns_].astype(np.int64).ravel()
    flags = model.behaviour_.output_model.backed_off(outputs, V)
    assert flags.sum() == 14
    np.testing.assert_array_equal(model.explain(X_test).backed_off, flags)


@pytest.mark.parametrize("estimator", [LogisticRegression(max_iter=500),
                                       GaussianMixture(n_components=1, random_state=0)],
                         ids=["classifier", "density"])
def test_terms_add_up_for_estimator_models(estimator):
    X, y, ids = _interleave(*_tours(levels=False))
    model = StochasticAutomatonClassifier(output_model=estimator, **OPTIONS).fit(X, y, ids)
    X_test, _, ids_test = _interleave(*_tours(3, 90, seed=6, levels=False), seed=3)
    ex = _check_against_reference(model, X_test, ids_test, dense=True)
    assert ex.term_names == ["transitions", "outputs"] and not ex.levels


def _recovery_case():
    """Pure counts: state 0 shows (0, 0), 1 shows (1, 1), 2 shows (2, 2); only 0->1->2."""
    mask = np.eye(3, dtype=bool) | np.eye(3, k=1, dtype=bool)
    X = np.array([[0, 0]] * 4 + [[1, 1]] * 4 + [[2, 2]] * 4)
    y = np.repeat([0, 1, 2], 4)
    X_test = np.array([[0, 0], [0, 0], [2, 2], [2, 2], [5, 5], [2, 2], [1, 1]])
    return X, y, X_test, mask


@pytest.mark.parametrize("output_model", [JointOutputModel(pseudocount=0.0, smoothing=0.0),
                                          IndependentOutputModel(pseudocount=0.0)],
                         ids=["joint", "independent"])
def test_terms_add_up_through_recoveries(output_model):
    X, y, X_test, mask = _recovery_case()
    model = StochasticAutomatonClassifier(output_model=output_model, transition_mask=mask,
                                          transition_bias=0.0, output_weight=1.0,
                                          temporal_strength=1.0).fit(X, y)
    ids = np.zeros(len(X_test), dtype=int)
    dense = isinstance(output_model, IndependentOutputModel)
    ex = _check_against_reference(model, X_test, ids, dense=dense)
    # 0 -> 2 is forbidden: a restart; (5, 5) no state shows: ignored; 2 -> 1 forbidden again
    assert ex.mode.tolist() == [0, 0, 1, 0, 2, 0, 1]
    assert ex.recoveries().tolist() == [2, 4, 6]
    assert "restarted" in ex.describe(2) and "ignored" in ex.describe(4)
    if dense:
        # both columns are impossible at the restart and at the ignored row
        assert ex.impossible_signals[[2, 4]].all() and not ex.impossible_signals[[0, 1]].any()


def test_the_impossible_signal_is_named():
    # x1 carries no information; x0 is 0 in state 0 and 1 in state 1 only
    X = np.array([[0, 0], [0, 1], [0, 0], [0, 1], [1, 0], [1, 1], [1, 0], [1, 1]])
    y = np.repeat([0, 1], 4)
    mask = np.array([[True, False], [True, True]])          # 0 -> 1 forbidden
    model = StochasticAutomatonClassifier(output_model=IndependentOutputModel(pseudocount=0.0),
                                          transition_mask=mask, output_weight=1.0,
                                          temporal_strength=1.0)
    model.fit(pd.DataFrame(X, columns=["obstacles", "noise"]), y, np.repeat([0, 1], 4))
    X_test = pd.DataFrame([[0, 0], [0, 1], [1, 0], [7, 1]], columns=["obstacles", "noise"])
    ex = model.explain(X_test)
    assert ex.mode.tolist() == [0, 0, 1, 2]
    assert ex.impossible_signals.tolist() == [[False, False], [False, False],
                                              [True, False], [True, False]]
    text = ex.describe(2)
    assert "could produce obstacles level 1" in text and "noise" not in text.split(";")[0]


def test_leaving_a_signal_out_is_the_filter_over_the_other_columns():
    X, y, ids = _interleave(*_tours())
    options = dict(OPTIONS, output_model=IndependentOutputModel(pseudocount=0.5))
    model = StochasticAutomatonClassifier(**options).fit(X, y, ids)
    X_test, _, ids_test = _interleave(*_tours(3, 90, seed=7), seed=4)
    ex = model.explain(X_test, ids_test)
    assert ex.without.shape == (len(X_test), 2, N_STATES)
    for j, keep in enumerate([[1, 2], [0, 2]]):
        # the automaton identified without column j has the same transitions and tables
        other = StochasticAutomatonClassifier(**dict(options, input_features=[1]))
        other.fit(X[:, keep], y, ids)
        np.testing.assert_allclose(other.behaviour_.transition, model.behaviour_.transition)
        np.testing.assert_allclose(ex.without[:, j], other.predict_proba(X_test[:, keep],
                                                                         ids_test),
                                   rtol=1e-9, atol=1e-12)
        # and the reference filter over the other column's likelihood
        filtered = reference_filter(other, X_test[:, keep], ids_test)[0]
        np.testing.assert_allclose(ex.without[:, j], filtered, rtol=1e-9, atol=1e-12)
    assert model.explain(X_test, ids_test, leave_out=False).without is None


class _ColumnsAsGiven(IndependentOutputModel):
    """The independent model through its per-signal contract only: explain cannot read the
    columns' likelihoods off its frame's tables."""

    def column_log_likelihoods(self, outputs):
        return super().column_log_likelihoods(outputs)


def test_a_per_signal_model_of_ones_own_is_explained_as_the_independent_model():
    X, y, ids = _interleave(*_tours())
    X_test, _, ids_test = _interleave(*_tours(3, 90, seed=7), seed=4)
    explained = []
    for output_model in (IndependentOutputModel(pseudocount=0.5),
                         _ColumnsAsGiven(pseudocount=0.5)):
        model = StochasticAutomatonClassifier(**dict(OPTIONS, output_model=output_model))
        explained.append(model.fit(X, y, ids).explain(X_test, ids_test))
    tables, given = explained
    np.testing.assert_allclose(given.terms, tables.terms, rtol=0, atol=TOL)
    np.testing.assert_allclose(given.normaliser, tables.normaliser, rtol=0, atol=TOL)
    np.testing.assert_allclose(given.signal_likelihood, tables.signal_likelihood, rtol=1e-14)
    np.testing.assert_allclose(given.without, tables.without, rtol=1e-12, atol=1e-15)


def test_the_beliefs_left_out_and_the_likelihoods_are_computed_when_first_read():
    X, y, ids = _interleave(*_tours())
    model = StochasticAutomatonClassifier(**dict(OPTIONS, output_model="independent"))
    model.fit(X, y, ids)
    ex = model.explain(X, ids)
    assert callable(ex.__dict__["_without_value"])
    # so are the columns' likelihoods, which telling a per-signal explanation does not read
    assert ex.per_signal and callable(ex.__dict__["_signal_likelihood_value"])
    outputs = X[:, model.output_columns_].astype(np.int64)
    columns = model.behaviour_.output_model.column_log_likelihoods(outputs)
    np.testing.assert_allclose(np.log(ex.signal_likelihood), columns, atol=1e-14)
    without = ex.without
    assert ex.without is without and not callable(ex.__dict__["_without_value"])
    # an explanation not yet read pickles with its left-out beliefs
    again = pickle.loads(pickle.dumps(model.explain(X, ids)))
    np.testing.assert_array_equal(again.without, without)
    np.testing.assert_allclose(without.sum(axis=2), 1.0, atol=1e-12)


def _decided_by_obstacles(seed=0):
    """Two zones: 'obstacles' tells them apart, 'noise' does not."""
    rng = np.random.default_rng(seed)
    z = np.repeat([0, 1, 0, 1], 50)
    obstacles = np.where(rng.random(len(z)) < 0.9, z, 1 - z)
    noise = rng.integers(0, 3, len(z))
    X = pd.DataFrame({"obstacles": obstacles, "noise": noise})
    return X, np.array(["road", "headland"])[z]


def test_describe_names_the_signal_that_decides():
    X, y = _decided_by_obstacles()
    model = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0,
                                          temporal_strength=1.0).fit(X, y)
    X_test, _ = _decided_by_obstacles(seed=1)
    times = 0.1 * np.arange(len(X_test))
    ex = model.explain(X_test, times=times)
    changes = ex.changes()
    assert changes.size >= 3
    for k in changes:
        assert ex.term_names[ex.decisive[k]] == "obstacles"
        text = ex.describe(int(k))
        assert text.startswith(f"at {times[k]:.4g} s the belief moved from ")
        evidence = text.split(": ", 1)[1]
        assert evidence.startswith("obstacles level")
        assert "P(level | " in evidence
    lines = ex.describe_changes()
    assert len(lines) == changes.size and all("moved from" in line for line in lines)
    summary = ex.describe(0, len(X_test))
    assert summary.splitlines()[0].startswith("from 0 s to ")
    assert len(summary.splitlines()) == 1 + changes.size


def test_explain_through_a_pipeline_and_a_selector():
    X, y = _decided_by_obstacles()
    X = X.assign(obstacles=X.obstacles + np.random.default_rng(0).normal(0, 0.1, len(X)))
    pipe = make_pipeline(OptimisedQuantiser(),
                         StochasticAutomatonClassifier(output_model="independent",
                                                       output_weight=1.0))
    pipe.fit(X, y)
    ex = explain(pipe, X)
    direct = pipe[-1].explain(pipe[0].transform(X))
    np.testing.assert_array_equal(ex.terms, direct.terms)
    assert ex.signal_names == ["obstacles", "noise"]
    assert ex.term_names == ["transitions", "obstacles", "noise"]
    np.testing.assert_allclose(ex.proba, pipe.predict_proba(X))
    selector = SequenceModelSelector(candidates={"automaton": pipe}, cv=2).fit(X, y)
    np.testing.assert_array_equal(explain(selector, X).terms, direct.terms)


def test_bad_input_is_a_clear_error():
    X, y = _decided_by_obstacles()
    model = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0)
    model.fit(X, y)
    with pytest.raises(ValueError, match="times must have one value per row"):
        model.explain(X, times=np.arange(3))
    with pytest.raises(ValueError, match="times must be finite"):
        model.explain(X, times=np.full(len(X), np.nan))
    with pytest.raises(ValueError, match="leave_out must be"):
        model.explain(X, leave_out="yes")
    ex = model.explain(X)
    with pytest.raises(ValueError, match="outside the"):
        ex.describe(len(X))
    with pytest.raises(TypeError, match="integer row"):
        ex.describe(1.5)
    with pytest.raises(ValueError, match="must come after"):
        ex.describe(5, 5)
    with pytest.raises(TypeError, match="has no explain"):
        explain(LogisticRegression().fit(X, y), X)
