"""Each output model owns its settings; every "auto" choice follows one rule.

The settings of an output model are its own constructor parameters, reached
from the automaton as ``output_model__<name>`` (scikit-learn's nested
parameters); a string is a registered model's name; the output weight is an
argument of the kernel inputs, never state of the output model; and the
choice rule is checked against its definition computed here.
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GridSearchCV, KFold, cross_val_score

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import (ClassifierOutputModel, CountingOutputModel,
                                  DensityOutputModel, IndependentOutputModel, JointOutputModel,
                                  OutputModel, StorableOutputModel, TunableOutputModel,
                                  keep_reference_unless_clearly_better)
from skautomata.datasets import make_quantisation_demo


@pytest.fixture(scope="module")
def levels():
    rng = np.random.default_rng(0)
    y = np.repeat(rng.integers(0, 3, 40), 25)
    X = np.where(rng.random((len(y), 2)) < 0.7, y[:, None], rng.integers(0, 3, (len(y), 2)))
    return X, y


def test_nested_parameters_reach_the_output_model_in_a_grid_search(levels):
    X, y = levels
    base = StochasticAutomatonClassifier(output_model=JointOutputModel(), output_weight=1.0)
    grid = [0.0, 1.0, np.inf]
    cv = KFold(3)
    search = GridSearchCV(base, {"output_model__smoothing": grid}, cv=cv).fit(X, y)
    # each candidate scores as the automaton built with that setting directly
    for smoothing, score in zip(search.cv_results_["param_output_model__smoothing"],
                                search.cv_results_["mean_test_score"]):
        direct = StochasticAutomatonClassifier(output_model=JointOutputModel(smoothing=smoothing),
                                               output_weight=1.0)
        assert score == pytest.approx(cross_val_score(direct, X, y, cv=cv).mean(), abs=1e-12)
    chosen = search.best_params_["output_model__smoothing"]
    assert search.best_estimator_.joint_smoothing_ == chosen
    assert base.get_params()["output_model__smoothing"] == "auto"  # the search cloned it


def test_a_string_is_a_registered_name_and_an_unknown_one_is_named(levels):
    X, y = levels
    as_name = StochasticAutomatonClassifier(output_model="independent", output_weight=1.0)
    as_model = StochasticAutomatonClassifier(output_model=IndependentOutputModel(),
                                             output_weight=1.0)
    np.testing.assert_array_equal(as_name.fit(X, y).predict_proba(X),
                                  as_model.fit(X, y).predict_proba(X))
    with pytest.raises(ValueError, match="'joints' is not the name of an output model.*joint"):
        StochasticAutomatonClassifier(output_model="joints").fit(X, y)
    # the wrappers of an estimator have names for the model file, not as aliases
    with pytest.raises(ValueError, match="not the name of an output model"):
        StochasticAutomatonClassifier(output_model="classifier").fit(X, y)


class _Uniform(OutputModel):
    """Every output equally likely in every state: the automaton is its Markov chain."""

    name = "test-uniform"
    takes_levels = False

    def fit(self, outputs, steps):
        self.n_states_ = steps.n_states
        return self

    def log_likelihood(self, outputs, V):
        return np.zeros((len(outputs), self.n_states_))


def test_a_users_model_is_reached_by_its_name_too(levels):
    X, y = levels
    by_name = StochasticAutomatonClassifier(output_model="test-uniform", output_weight=1.0,
                                            initial_state="uniform").fit(X.astype(float), y)
    proba = by_name.predict_proba(X.astype(float))
    # no evidence: the belief follows the chain from the uniform start
    T = by_name.transition_matrix_[0]
    expected = np.full(3, 1 / 3)
    for k in range(5):
        np.testing.assert_allclose(proba[k], expected, atol=1e-12)
        expected = expected @ T


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_the_output_weight_is_an_argument_never_state_of_the_output_model(levels, output_model):
    X, y = levels
    clf = StochasticAutomatonClassifier(output_model=output_model).fit(X, y)
    model = clf.behaviour_.output_model
    assert not hasattr(model, "weight")
    V = np.zeros(len(X), dtype=np.int64)
    at_one = model.frame(X, V, 1.0)
    for g in (0.05, 0.7, 1.4):
        weighted = model.frame(X, V, g)
        np.testing.assert_array_equal(weighted.W, at_one.W)
        np.testing.assert_allclose(weighted.O, at_one.O ** g, rtol=1e-13)
    # the automaton's weight is the one its kernel and its frames use
    frame = clf.behaviour_.frame(X, V)
    np.testing.assert_allclose(frame.O, at_one.O ** clf.output_weight_, rtol=1e-13)


def test_the_capabilities_of_the_built_in_models():
    assert isinstance(JointOutputModel(), (CountingOutputModel, TunableOutputModel,
                                           StorableOutputModel))
    assert isinstance(IndependentOutputModel(), CountingOutputModel)
    assert not isinstance(IndependentOutputModel(), TunableOutputModel)
    classifier = ClassifierOutputModel(LogisticRegression())
    assert isinstance(classifier, TunableOutputModel)
    assert not isinstance(classifier, CountingOutputModel)
    assert not isinstance(DensityOutputModel(LogisticRegression()), TunableOutputModel)
    assert JointOutputModel(smoothing=1.0).tuning_grid() is None
    assert ClassifierOutputModel(LogisticRegression(), floor=0.1).tuning_grid() is None


def test_an_estimator_becomes_the_wrapper_of_its_kind():
    from sklearn.mixture import GaussianMixture

    X, y = make_quantisation_demo(600, random_state=0)
    clf = StochasticAutomatonClassifier(output_model=LogisticRegression(), output_weight=1.0)
    assert type(clf.fit(X, y).behaviour_.output_model) is ClassifierOutputModel
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        density = StochasticAutomatonClassifier(output_model=GaussianMixture(1),
                                                output_weight=1.0).fit(X, y)
    assert type(density.behaviour_.output_model) is DensityOutputModel
    assert not hasattr(density, "emission_floor_")
    # the same estimator in its wrapper, the floor set there, is the same model
    wrapped = StochasticAutomatonClassifier(output_model=ClassifierOutputModel(
        LogisticRegression(), floor=1e-6), output_weight=1.0).fit(X, y)
    np.testing.assert_array_equal(wrapped.predict_proba(X), clf.predict_proba(X))
    assert clone(wrapped).get_params()["output_model__floor"] == 1e-6


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 6), st.integers(2, 4), st.integers(0, 3), st.randoms())
def test_the_rule_keeps_the_reference_unless_clearly_better(n_folds, n_candidates, reference,
                                                            random):
    reference = min(reference, n_candidates - 1)
    rng = np.random.default_rng(random.randint(0, 2**32 - 1))
    folds = rng.normal(0.5, 0.05, (n_folds, n_candidates)) + rng.normal(0, 0.1, n_candidates)
    means = folds.mean(axis=0)
    chosen = keep_reference_unless_clearly_better(means, folds, reference)
    best = int(np.argmin(means))
    gain = folds[:, reference] - folds[:, best]
    # the definition: the best moves the choice only if its mean gain over the reference
    # exceeds one standard error of the per-fold gains
    clearly = gain.mean() > gain.std(ddof=1) / np.sqrt(n_folds)
    assert chosen == (best if best != reference and clearly else reference)
