"""An output model written outside the package, as one class, runs through every consumer.

A Poisson output model for count signals: fit, filter, smoother, Viterbi,
the online observer and the model file, each checked against a brute-force
computation with scipy's Poisson pmf (every state path of a short sequence
enumerated), not against the library's own kernels.
"""

import itertools

import numpy as np
import pytest
from scipy.special import gammaln
from scipy.stats import poisson

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import OutputModel, StorableOutputModel
from skautomata.inference import ModelFileError, RecursiveObserver, load_model, save_model


class PoissonOutputs(StorableOutputModel, OutputModel):
    """Independent Poisson counts per output column, a rate per state."""

    name = "test-poisson"
    takes_levels = False

    def __init__(self, prior_rate=0.5):
        self.prior_rate = prior_rate

    def fit(self, outputs, steps):
        totals = np.zeros((steps.n_states, outputs.shape[1]))
        np.add.at(totals, steps.Z, outputs)
        counts = np.bincount(steps.Z, minlength=steps.n_states)[:, None]
        self.rates_ = (totals + self.prior_rate) / (counts + 1.0)
        return self

    def log_likelihood(self, outputs, V):
        return (outputs @ np.log(self.rates_).T - self.rates_.sum(axis=1)
                - gammaln(outputs + 1).sum(axis=1, keepdims=True))

    def fitted_attributes(self):
        return {"rates_": self.rates_}

    def to_arrays(self):
        return {"prior_rate": self.prior_rate}, {"rates": self.rates_}

    @classmethod
    def from_arrays(cls, meta, arrays, *, n_states, n_inputs, n_outputs):
        rates = arrays.array("rates", (n_states, n_outputs))
        if np.any(rates <= 0):
            arrays.fail("array 'rates' must be positive")
        model = cls(meta.get("prior_rate", 0.5))
        model.rates_ = rates
        return model


@pytest.fixture(scope="module")
def counts():
    """Two count columns and a motion input; state 1 counts high, state 2 in between."""
    rng = np.random.default_rng(3)
    z = np.repeat([0, 1, 2, 1, 0, 2, 0], 40)
    rates = np.array([[1.0, 4.0], [6.0, 1.0], [3.0, 3.0]])
    X = np.column_stack([rng.integers(0, 2, len(z)), rng.poisson(rates[z])]).astype(float)
    return X, z


def _fitted(counts, **params):
    X, z = counts
    return StochasticAutomatonClassifier(output_model=PoissonOutputs(), input_features=[0],
                                         output_weight=1.0, **params).fit(X, z)


def _step_likelihoods(clf, X):
    """P(w_k | z) from scipy, independent of the output model's own formula."""
    rates = clf.rates_
    return np.prod(poisson.pmf(X[:, None, 1:], rates[None]), axis=2)


def _brute_force(clf, X):
    """Every state path of X enumerated: filtered, smoothed marginals and the best path."""
    lik, T, P0 = _step_likelihoods(clf, X), clf.transition_matrix_, clf.initial_distribution_
    V = X[:, 0].astype(int)
    n, N = lik.shape
    paths = np.array(list(itertools.product(range(N), repeat=n)))
    weight = P0[paths[:, 0]] * lik[0, paths[:, 0]]
    for k in range(1, n):
        weight = weight * T[V[k - 1], paths[:, k - 1], paths[:, k]] * lik[k, paths[:, k]]
    smoothed = np.stack([np.bincount(paths[:, k], weights=weight, minlength=N)
                         for k in range(n)]) / weight.sum()
    filtered = []
    for k in range(n):
        prefix = np.ones(len(paths)) * P0[paths[:, 0]] * lik[0, paths[:, 0]]
        for j in range(1, k + 1):
            prefix = prefix * T[V[j - 1], paths[:, j - 1], paths[:, j]] * lik[j, paths[:, j]]
        # every path shares the prefix up to k; count each prefix once
        marginal = np.bincount(paths[:, k], weights=prefix, minlength=N)
        filtered.append(marginal / marginal.sum())
    return np.array(filtered), smoothed, paths[np.argmax(weight)]


def test_fit_publishes_what_the_output_model_says(counts):
    clf = _fitted(counts)
    X, z = counts
    expected = [(X[z == s, 1:].sum(axis=0) + 0.5) / ((z == s).sum() + 1) for s in range(3)]
    np.testing.assert_allclose(clf.rates_, expected)
    assert clf.score(X, z) > 0.8


def test_filter_smoother_and_viterbi_equal_brute_force(counts):
    clf = _fitted(counts)
    X = counts[0][[0, 1, 2, 45, 46, 90, 91]]
    filtered, smoothed, best = _brute_force(clf, X)
    np.testing.assert_allclose(clf.predict_proba(X), filtered, atol=1e-12)
    np.testing.assert_allclose(clf.predict_proba_smoothed(X), smoothed, atol=1e-12)
    np.testing.assert_array_equal(clf.predict_viterbi(X), clf.classes_[best])
    result = clf.filter(X)
    lik = _step_likelihoods(clf, X)
    assert np.isclose(result.log_likelihood.sum(), np.log(_sequence_probability(clf, X, lik)))


def _sequence_probability(clf, X, lik):
    """P(w_0..n) by the forward recursion written out in numpy."""
    T, V = clf.transition_matrix_, X[:, 0].astype(int)
    alpha = clf.initial_distribution_ * lik[0]
    for k in range(1, len(X)):
        alpha = (alpha @ T[V[k - 1]]) * lik[k]
    return alpha.sum()


def test_online_observer_gives_the_batch_rows(counts):
    clf = _fitted(counts)
    X = counts[0][:60]
    obs = RecursiveObserver(clf)
    online = np.vstack([obs.update(row) for row in X])
    np.testing.assert_allclose(online, clf.predict_proba(X), atol=1e-12)


def test_output_weight_auto_and_a_refit_forget_nothing_stale(counts):
    X, z = counts
    clf = StochasticAutomatonClassifier(output_model=PoissonOutputs(), input_features=[0],
                                        output_weight="auto").fit(X, z)
    assert clf.output_weight_ in clf.output_weight_grid_
    clf.set_params(output_model="joint").fit(X.astype(int), z)
    assert not hasattr(clf, "rates_")


def test_save_and_load_through_the_model_file(counts, tmp_path):
    clf = _fitted(counts)
    X = counts[0][:80]
    obs = load_model(save_model(clf, tmp_path / "poisson.npz"))
    online = np.vstack([obs.update(row).copy() for row in X])
    np.testing.assert_allclose(online, clf.predict_proba(X), atol=1e-12)
    np.testing.assert_array_equal(obs.automaton.rates_, clf.rates_)
    np.testing.assert_allclose(obs.automaton.predict_proba(X), clf.predict_proba(X), atol=1e-12)


def test_an_unnamed_output_model_is_refused_by_the_model_file(counts, tmp_path):
    class Unnamed(PoissonOutputs):
        name = None

    X, z = counts
    clf = StochasticAutomatonClassifier(output_model=Unnamed(), input_features=[0],
                                        output_weight=1.0).fit(X, z)
    with pytest.raises(ValueError, match="has no name"):
        save_model(clf, tmp_path / "unnamed.npz")


def test_a_file_naming_an_unknown_output_model_is_refused(counts, tmp_path):
    import json

    clf = _fitted(counts)
    path = save_model(clf, tmp_path / "m.npz")
    with np.load(path) as archive:
        arrays = {k: archive[k] for k in archive.files}
    from skautomata.inference.model_file import checksum

    header = json.loads(arrays.pop("__header__").tobytes())
    header["output_model"]["name"] = "os.system"
    header["checksum"] = checksum(header, arrays)
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(ModelFileError, match="not an output model known"):
        load_model(tmp_path / "bad.npz")
