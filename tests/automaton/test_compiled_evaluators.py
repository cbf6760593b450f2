"""The compiled tree and linear evaluators equal scikit-learn's predict_proba."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression, LogisticRegressionCV, SGDClassifier

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton.output_models._linear import LinearModel
from skautomata.automaton.output_models._trees import TreeEnsemble


def _rows_one_by_one(evaluator, X):
    raw = np.empty(evaluator.baseline.size if isinstance(evaluator, TreeEnsemble)
                   else evaluator.coef.shape[0])
    out = np.empty((len(X), evaluator.classes_.size))
    for i, x in enumerate(np.ascontiguousarray(X, dtype=float)):
        evaluator.proba_row(x, raw, out[i])
    return out


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n_features=st.integers(1, 4),
       n_classes=st.integers(2, 4), nan_share=st.sampled_from([0.0, 0.05, 0.3]),
       train_nan=st.booleans())
def test_tree_kernel_equals_predict_proba_with_nans_ties_and_infinities(
        seed, n_features, n_classes, nan_share, train_nan):
    rng = np.random.default_rng(seed)
    n = 300
    X = rng.normal(size=(n, n_features))
    X[:, 0] = np.round(X[:, 0], 1)  # repeated values: thresholds between them
    y = np.clip(np.digitize(X[:, 0] + 0.5 * rng.normal(size=n),
                            np.linspace(-1, 1, n_classes - 1)), 0, n_classes - 1)
    y[:n_classes] = np.arange(n_classes)
    if train_nan:  # else NaN at predict time goes to the child with more samples
        X[rng.random(X.shape) < 0.1] = np.nan
    hgb = HistGradientBoostingClassifier(max_iter=8, max_leaf_nodes=7, random_state=0)
    hgb.fit(X, y)
    trees = TreeEnsemble.from_estimator(hgb)
    test = rng.normal(size=(200, n_features)) * 1.5
    test[rng.random(test.shape) < nan_share] = np.nan
    # values exactly on the thresholds go left, as in scikit-learn
    thresholds = trees.nodes["threshold"][(trees.nodes["is_leaf"] == 0)
                                          & np.isfinite(trees.nodes["threshold"])]
    features = trees.nodes["feature"][(trees.nodes["is_leaf"] == 0)
                                      & np.isfinite(trees.nodes["threshold"])]
    for k, (f, t) in enumerate(zip(features[:50], thresholds[:50])):
        test[k, f] = t
    test[-1], test[-2] = np.inf, -np.inf
    expected = hgb.predict_proba(test)
    np.testing.assert_allclose(trees.predict_proba(test), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_rows_one_by_one(trees, test), expected, rtol=0, atol=1e-12)


def test_a_split_on_missing_values_sends_every_number_left():
    """scikit-learn's threshold +inf: NaN right, every number (inf included) left."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(400, 1))
    y = (np.arange(400) % 2).astype(int)
    X[y == 1] = np.nan  # the class is whether the value is missing
    hgb = HistGradientBoostingClassifier(max_iter=3, random_state=0).fit(X, y)
    trees = TreeEnsemble.from_estimator(hgb)
    assert np.isposinf(trees.nodes["threshold"]).any()
    test = np.array([[np.nan], [0.0], [np.inf], [-np.inf], [1e308]])
    np.testing.assert_allclose(_rows_one_by_one(trees, test), hgb.predict_proba(test),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("estimator, link", [
    (LogisticRegression(), "softmax"), (LogisticRegressionCV(cv=3), "softmax"),
    (SGDClassifier(loss="log_loss", random_state=0), "ovr")])
@pytest.mark.parametrize("n_classes", [2, 3])
def test_linear_evaluator_equals_predict_proba(estimator, link, n_classes):
    rng = np.random.default_rng(n_classes)
    X = rng.normal(size=(300, 3)) * [1.0, 10.0, 0.1]
    y = np.digitize(X[:, 0] + X[:, 1] / 10, np.linspace(-1, 1, n_classes - 1))
    estimator.fit(X, y)
    linear = LinearModel.from_estimator(estimator)
    assert linear.link_name == ("sigmoid" if n_classes == 2 else link)
    test = rng.normal(size=(100, 3)) * 30
    expected = estimator.predict_proba(test)
    np.testing.assert_allclose(linear.predict_proba(test), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_rows_one_by_one(linear, test), expected, rtol=0, atol=1e-12)


def test_unsupported_estimators_are_not_exported():
    X = np.random.default_rng(0).normal(size=(100, 2))
    y = (X[:, 0] > 0).astype(int)
    assert not LinearModel.supports(SGDClassifier(loss="hinge").fit(X, y))
    assert not LinearModel.supports(SGDClassifier(loss="modified_huber").fit(X, y))
    with pytest.raises(ValueError, match="not a fitted"):
        TreeEnsemble.from_estimator(LogisticRegression().fit(X, y))
    hgb = HistGradientBoostingClassifier(max_iter=2, categorical_features=[0])
    with pytest.raises(ValueError, match="categorical features"):
        TreeEnsemble.from_estimator(hgb.fit(np.abs(np.round(X)), y))


def test_the_in_memory_observer_uses_the_compiled_trees():
    from skautomata.inference import RecursiveObserver

    rng = np.random.default_rng(3)
    y = (np.arange(600) // 40) % 3
    X = rng.normal(y[:, None], 1.0, size=(600, 2))
    X[rng.random(X.shape) < 0.1] = np.nan
    clf = StochasticAutomatonClassifier(
        output_model=HistGradientBoostingClassifier(max_iter=10, random_state=0),
        output_weight=1.0, temporal_strength=1.0).fit(X[:400], y[:400])
    obs = RecursiveObserver(clf)
    assert isinstance(obs._encoder.evaluator, TreeEnsemble)
    online = np.array([obs.update(row).copy() for row in X[400:]])
    np.testing.assert_allclose(online, clf.predict_proba(X[400:]), rtol=0, atol=1e-12)
