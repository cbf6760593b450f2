"""Counts are sufficient statistics: folds by summing, learning in pieces by adding."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression

from skautomata import StochasticAutomatonClassifier
from skautomata._core import truth_log_loss
from skautomata.automaton import IndependentOutputModel, JointOutputModel, LabelledSteps
from skautomata.automaton._identification import count_steps, identify, identify_counts
from skautomata.automaton._tuning import FoldModels, sum_counts
from skautomata.automaton._steps import run_starts


def _table(rng, n=900, n_states=3):
    X = rng.integers(0, 4, (n, 4))
    X[:, 3] = rng.integers(0, 2, n)  # the input column
    y = np.repeat(rng.integers(0, n_states, n // 10 + 1), 10)[:n]
    X[:, 0] = np.where(rng.random(n) < 0.6, y, X[:, 0])
    return X, y


def _same_model(a, b, Xt):
    np.testing.assert_allclose(a.transition_matrix_, b.transition_matrix_, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.initial_distribution_, b.initial_distribution_, rtol=0,
                               atol=1e-12)
    np.testing.assert_allclose(a.predict_proba(Xt), b.predict_proba(Xt), rtol=0, atol=1e-12)


def _steps(Z, V, starts, n_states=3, n_inputs=2):
    return LabelledSteps(Z=Z, V=V, starts=starts, weight=np.array([1.0, 2.0, 0.5])[:n_states],
                         mask=np.ones((n_inputs, n_states, n_states), dtype=bool))


@pytest.mark.parametrize("spec", [JointOutputModel(), IndependentOutputModel(0.5)])
@pytest.mark.parametrize("n_sequences", [1, 7])
def test_fold_models_from_summed_counts_equal_refits(rng, spec, n_sequences):
    """Each fold's model from the other folds' counts = the model refitted on those rows."""
    X, y = _table(rng)
    starts = np.linspace(0, len(y), n_sequences + 1).astype(np.int64)
    steps = _steps(y, X[:, 3].astype(np.int64), starts)
    outputs = X[:, :3]
    folds = FoldModels(spec, outputs, steps, 3, transition_bias=1.0, initial_state="frequency")
    assert folds.fold_counts is not None  # a counting model: no refit
    for f in range(3):
        train = np.flatnonzero(folds.fold != f)
        part = LabelledSteps(Z=y[train], V=steps.V[train],
                             starts=run_starts(folds.piece[train]), weight=steps.weight,
                             mask=steps.mask)
        refit = identify(clone(spec), outputs[train], part, transition_bias=1.0,
                         initial_state="frequency")
        summed = folds.train_model(f)
        np.testing.assert_allclose(summed.transition, refit.transition, atol=1e-12)
        np.testing.assert_allclose(summed.initial, refit.initial, atol=1e-12)
        test = np.flatnonzero(folds.fold == f)
        a = summed.output_model.frame(outputs[test], steps.V[test])
        b = refit.output_model.frame(outputs[test], steps.V[test])
        np.testing.assert_array_equal(a.W, b.W)
        np.testing.assert_allclose(a.O, b.O, atol=1e-12)
    whole = identify(clone(spec), outputs, steps, transition_bias=1.0,
                     initial_state="frequency")
    total = folds.full_counts()
    from_total = identify_counts(clone(spec), total, steps.weight, steps.mask,
                                 transition_bias=1.0, initial_state="frequency")
    np.testing.assert_allclose(from_total.transition, whole.transition, atol=1e-12)


def test_estimator_output_models_are_refitted_per_fold(rng):
    X, y = _table(rng, n=300)
    steps = _steps(y, np.zeros(len(y), dtype=np.int64), np.array([0, 300]), n_inputs=1)
    from skautomata.automaton import ClassifierOutputModel

    folds = FoldModels(ClassifierOutputModel(LogisticRegression()), X[:, :3].astype(float),
                       steps, 3, transition_bias=1.0, initial_state="frequency")
    assert folds.fold_counts is None and folds.full_counts() is None
    assert folds.train_model(0).output_weight == 1.0


@settings(max_examples=30, deadline=None)
@given(st.data())
def test_counts_of_two_parts_add_up_to_the_counts_of_both(data):
    """count(a) + count(b) identifies the same model as count(a and b), tuples and values
    met in one part only included."""
    n_a = data.draw(st.integers(1, 40))
    n_b = data.draw(st.integers(1, 40))
    levels = st.integers(-3, 5) | st.sampled_from([10**9, -10**9, 2**40])  # sparse too
    rows = data.draw(st.lists(st.tuples(levels, levels), min_size=n_a + n_b,
                              max_size=n_a + n_b))
    Z = np.array(data.draw(st.lists(st.integers(0, 2), min_size=n_a + n_b,
                                    max_size=n_a + n_b)))
    outputs = np.array(rows, dtype=np.int64)
    V = np.array(data.draw(st.lists(st.integers(0, 1), min_size=n_a + n_b,
                                    max_size=n_a + n_b)))
    weight = np.array([1.0, 2.0, 0.5])
    for spec in (JointOutputModel(), IndependentOutputModel()):
        a = count_steps(spec, outputs[:n_a], _steps(Z[:n_a], V[:n_a], np.array([0, n_a])))
        b = count_steps(spec, outputs[n_a:], _steps(Z[n_a:], V[n_a:], np.array([0, n_b])))
        both = _steps(Z, V, np.array([0, n_a, n_a + n_b]))
        summed = clone(spec).fit_counts((a + b).output, weight)
        ref = clone(spec).fit(outputs, LabelledSteps(Z, V, both.starts, weight, both.mask))
        f_sum, f_ref = summed.frame(outputs, V, 0.7), ref.frame(outputs, V, 0.7)
        np.testing.assert_array_equal(f_sum.W, f_ref.W)
        np.testing.assert_allclose(f_sum.O, f_ref.O, atol=1e-12)
        # taking a part away again leaves the other part's model
        only_b = clone(spec).fit_counts((a + b + -a).output, weight)
        ref_b = clone(spec).fit(outputs[n_a:], LabelledSteps(Z[n_a:], V[n_a:],
                                                              np.array([0, n_b]), weight,
                                                              both.mask))
        np.testing.assert_allclose(only_b.frame(outputs, V, 0.7).O,
                                   ref_b.frame(outputs, V, 0.7).O, atol=1e-12)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
@pytest.mark.parametrize("class_weight", [None, "balanced"])
def test_partial_fit_in_pieces_equals_one_fit(rng, output_model, class_weight):
    """Batches that cut sequences (ids met again continue them) give the fit of all rows."""
    X, y = _table(rng)
    ids = np.repeat([5, 9, 2], 300)
    kw = dict(output_model=output_model, output_weight=0.4, input_features=[3],
              class_weight=class_weight, temporal_strength=0.5)
    whole = StochasticAutomatonClassifier(**kw).fit(X, y, sequence_ids=ids)
    pieces = StochasticAutomatonClassifier(**kw)
    for a, b in [(0, 150), (150, 420), (420, 700), (700, 900)]:
        pieces.partial_fit(X[a:b], y[a:b], sequence_ids=ids[a:b], classes=[0, 1, 2])
    Xt, _ = _table(rng, n=300)
    _same_model(pieces, whole, Xt)


def test_partial_fit_without_ids_continues_one_sequence(rng):
    X, y = _table(rng)
    whole = StochasticAutomatonClassifier(output_weight=1.0).fit(X, y)
    pieces = StochasticAutomatonClassifier(output_weight=1.0)
    pieces.partial_fit(X[:333], y[:333], classes=np.unique(y)).partial_fit(X[333:], y[333:])
    _same_model(pieces, whole, X[:200])


def test_partial_fit_after_fit_adds_a_tour_and_keeps_the_auto_choices(rng):
    X, y = _table(rng)
    ids = np.repeat(np.arange(6), 150)
    first = StochasticAutomatonClassifier().fit(X[:600], y[:600], sequence_ids=ids[:600])
    chosen = (first.output_weight_, first.temporal_strength_,
              first.behaviour_.output_model.smoothing_)
    first.partial_fit(X[600:], y[600:], sequence_ids=ids[600:])
    assert (first.output_weight_, first.temporal_strength_,
            first.behaviour_.output_model.smoothing_) == chosen
    fixed = StochasticAutomatonClassifier(output_weight=chosen[0], temporal_strength=chosen[1],
                                          output_model=JointOutputModel(smoothing=chosen[2])
                                          ).fit(X, y, sequence_ids=ids)
    _same_model(first, fixed, X[:200])


def test_partial_fit_refuses_what_it_cannot_learn(rng):
    X, y = _table(rng, n=200)
    model = StochasticAutomatonClassifier(output_weight=1.0, input_features=[3])
    with pytest.raises(ValueError, match="classes must be given"):
        model.partial_fit(X, y)
    with pytest.raises(ValueError, match="label 7, which is not among the classes"):
        model.partial_fit(X, np.where(y == 0, 7, y), classes=[0, 1, 2])
    model.partial_fit(X, y, classes=[0, 1, 2])
    with pytest.raises(ValueError, match="differ from those of the first call"):
        model.partial_fit(X, y, classes=[0, 1])
    bad = X.copy()
    bad[0, 3] = 5
    with pytest.raises(ValueError, match="outside the input range"):
        model.partial_fit(bad, y)
    over_lr = StochasticAutomatonClassifier(output_model=LogisticRegression(), output_weight=1.0)
    with pytest.raises(ValueError, match="identified from counts"):
        over_lr.partial_fit(X.astype(float), y, classes=[0, 1, 2])


def test_partial_fit_with_a_class_not_yet_seen(rng):
    X, y = _table(rng, n=400)
    model = StochasticAutomatonClassifier(output_weight=1.0, class_weight="balanced")
    model.partial_fit(X[y != 2], y[y != 2], classes=[0, 1, 2])
    proba = model.predict_proba(X)
    assert proba.shape == (400, 3) and np.all(np.isfinite(proba))
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    model.partial_fit(X[y == 2], y[y == 2], sequence_ids=np.full((y == 2).sum(), 1))
    assert model.predict(X[y == 2]).tolist().count(2) > 0


def test_truth_log_loss_equals_numpy(rng):
    p = rng.dirichlet(np.ones(4), size=1000)
    p[::7, 0] = 0.0  # floored
    z = rng.integers(0, 4, 1000)
    expected = -np.log(np.maximum(p[np.arange(1000), z], 1e-15)).sum()
    assert truth_log_loss(p, z) == pytest.approx(expected, rel=1e-13)
    with pytest.raises(ValueError, match="floor"):
        truth_log_loss(p, z, floor=0.0)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), width=st.integers(0, 4), same=st.booleans(),
       low=st.sampled_from([-3, 0, 2**40]))
def test_merge_keyed_adds_the_counts_of_equal_keys(seed, width, same, low):
    """The union of two keyed tables, against a dictionary: 1-D or row keys, shared or not."""
    from skautomata.automaton._counts import merge_keyed

    rng = np.random.default_rng(seed)

    def table(n):
        keys = low + rng.integers(0, 5, (n, width) if width else n)
        keys = np.unique(keys, axis=0) if width else np.unique(keys)
        return keys[rng.permutation(len(keys))], rng.random((len(keys), 2))

    keys_a, counts_a = table(int(rng.integers(0, 12)))
    keys_b, counts_b = table(int(rng.integers(1, 12)))
    if same:  # the same keys in both tables (sorted: the case added without a union)
        keys_a = keys_b = np.unique(keys_b, axis=0) if width else np.unique(keys_b)
        counts_b = rng.random((len(keys_b), 2))
        counts_a = rng.random((len(keys_a), 2))
    keys, counts, where_a, where_b = merge_keyed(keys_a, counts_a, keys_b, counts_b)
    expected = {}
    for k, c in [*zip(keys_a.tolist(), counts_a), *zip(keys_b.tolist(), counts_b)]:
        expected[str(k)] = expected.get(str(k), 0) + c
    assert len(keys) == len(expected)
    for k, c in zip(keys, counts):
        np.testing.assert_allclose(c, expected[str(k.tolist())], rtol=1e-15)
    order = np.lexsort(keys.T[::-1]) if width else np.argsort(keys)
    np.testing.assert_array_equal(order, np.arange(len(keys)))  # sorted union
    np.testing.assert_array_equal(keys[where_a], keys_a)
    np.testing.assert_array_equal(keys[where_b], keys_b)


def test_powers_equal_each_scalar_power(rng):
    """Every output weight's table at once, bit for bit the scalar powers (sqrt for 0.5)."""
    from skautomata._core import powers
    from skautomata.automaton import OUTPUT_WEIGHT_GRID

    values = rng.random((30, 4)) * rng.choice([1e-300, 1e-9, 1.0, 1e6], (30, 4))
    values[0, 0] = 0.0
    exponents = (*OUTPUT_WEIGHT_GRID, 2.0, 0.0, -1.0, 3.0)
    with np.errstate(divide="ignore"):
        expected = np.stack([values ** float(g) for g in exponents])
        np.testing.assert_array_equal(powers(values, exponents), expected)


def test_powers_by_exp_and_log_agree_with_the_powers(rng):
    """exact=False: exp(g log x), within (1 + |g log x|) units in the last place; 0 stays 0,
    and so does a power that underflows."""
    from skautomata._core import powers
    from skautomata.automaton import OUTPUT_WEIGHT_GRID

    values = rng.random((300, 4)) * rng.choice([1e-300, 1e-9, 1.0], (300, 4))
    values[0, 0] = 0.0
    fast = powers(values, OUTPUT_WEIGHT_GRID, exact=False)
    exact = powers(values, OUTPUT_WEIGHT_GRID)
    g = np.reshape(OUTPUT_WEIGHT_GRID, (-1, 1, 1))
    with np.errstate(divide="ignore"):
        ulps = 1 + np.abs(g * np.log(values))
    zero = exact == 0
    assert (fast[zero] == 0).all() and zero[:, 0, 0].all()
    error = np.abs(fast - exact)[~zero] / exact[~zero]
    assert (error <= ulps[~zero] * np.finfo(float).eps).all()


@pytest.mark.parametrize("spec", [JointOutputModel(), IndependentOutputModel(0.5)])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_parts=st.integers(1, 4))
def test_counting_parts_in_one_pass_equals_counting_each(spec, seed, n_parts):
    """count_parts gives each part what count gives on that part's rows (its sequences
    whole): the same identified model, and the parts' sum is the whole table's counts."""
    from skautomata.automaton._identification import count_step_parts

    rng = np.random.default_rng(seed)
    X, y = _table(rng, n=int(rng.integers(40, 300)))
    n = len(y)
    starts = np.unique(np.concatenate([[0, n], rng.integers(1, n, 6)])).astype(np.int64)
    steps = _steps(y, X[:, 3].astype(np.int64), starts)
    sequence = np.repeat(np.arange(len(starts) - 1), np.diff(starts))
    part = rng.integers(0, n_parts, len(starts) - 1)[sequence]  # whole sequences per part
    outputs = X[:, :3]
    parts = count_step_parts(spec, outputs, steps, part, n_parts)
    whole = count_steps(spec, outputs, steps)
    options = dict(transition_bias=1.0, initial_state="frequency")
    for p in range(n_parts):
        rows = np.flatnonzero(part == p)
        if rows.size == 0:
            continue
        alone = count_steps(spec, outputs[rows], steps.of_rows(rows, sequence))
        np.testing.assert_array_equal(parts[p].trans, alone.trans)
        np.testing.assert_array_equal(parts[p].start, alone.start)
        a = identify_counts(clone(spec), parts[p], steps.weight, steps.mask, **options)
        b = identify_counts(clone(spec), alone, steps.weight, steps.mask, **options)
        np.testing.assert_allclose(a.transition, b.transition, atol=1e-12)
        fa, fb = a.output_model.frame(outputs, steps.V), b.output_model.frame(outputs, steps.V)
        np.testing.assert_array_equal(fa.W, fb.W)
        np.testing.assert_allclose(fa.O, fb.O, atol=1e-12)
    total = identify_counts(clone(spec), sum_counts(parts), steps.weight, steps.mask, **options)
    reference = identify_counts(clone(spec), whole, steps.weight, steps.mask, **options)
    np.testing.assert_allclose(total.transition, reference.transition, atol=1e-12)
    np.testing.assert_allclose(total.output_model.frame(outputs, steps.V).O,
                               reference.output_model.frame(outputs, steps.V).O, atol=1e-12)
