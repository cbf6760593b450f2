"""One answer for one row: the online observer and the batch ``predict_proba`` give the same
belief, or both refuse the row with the same exception type.

Rows are drawn with extreme finite values (near the largest double, whose decision scores
overflow a linear classifier), infinities, NaN, huge integers and strings, after a prefix of
ordinary rows, for a quantised pipeline and an automaton over a logistic regression (fitted, and
read back from a model file, where it runs as its compiled arrays, and behind a scaler).
"""

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import RecursiveObserver, load_model, save_model

PREFIX = 5


@pytest.fixture(scope="module")
def data():
    return make_quantisation_demo(600, random_state=0)


@pytest.fixture(scope="module")
def models(data, tmp_path_factory):
    X, y = data
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        quantised = make_pipeline(OptimisedQuantiser(),
                                  StochasticAutomatonClassifier(output_weight=1.0)).fit(X, y)
        logistic = StochasticAutomatonClassifier(output_model=LogisticRegression(),
                                                 output_weight=1.0).fit(X, y)
        scaled = make_pipeline(StandardScaler(), StochasticAutomatonClassifier(
            output_model=LogisticRegression(), output_weight=1.0)).fit(X, y)
    path = save_model(logistic, tmp_path_factory.mktemp("model") / "logistic.npz")
    from_file = load_model(path).automaton
    return {"quantised": quantised, "logistic": logistic, "logistic-from-file": from_file,
            "scaled-logistic": scaled}


values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 1.7e308, -1.7e308, 5e-324, -0.0, 1e20]),
    st.integers(-(10 ** 30), 10 ** 30),
    st.text(max_size=3),
    st.sampled_from(["1.5", "nan", "inf", " 2", None]),
)


def _online(model, X, row):
    observer = RecursiveObserver(model)
    for x in X[:PREFIX]:
        observer.update(x)
    try:
        return observer.update(list(row)).copy()
    except Exception as exc:  # the type is what is compared
        return exc


def _batch(model, X, row):
    rows = np.empty((PREFIX + 1, X.shape[1]), dtype=object)
    rows[:PREFIX] = X[:PREFIX]
    rows[PREFIX] = row
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return model.predict_proba(rows)[-1]
    except Exception as exc:
        return exc


@pytest.mark.parametrize("name", ["quantised", "logistic", "logistic-from-file",
                                  "scaled-logistic"])
@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(row=st.lists(values, min_size=2, max_size=2))
def test_update_and_predict_proba_agree_on_every_row(models, data, name, row):
    X, _ = data
    model = models[name]
    online, batch = _online(model, X, row), _batch(model, X, row)
    if isinstance(online, Exception) or isinstance(batch, Exception):
        assert type(online) is type(batch), (online, batch)
    else:
        np.testing.assert_allclose(online, batch, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["logistic", "logistic-from-file"])
def test_a_row_whose_decision_scores_overflow_is_refused_by_both(models, data, name):
    """1.7e308 in both columns is finite, but the logistic decision scores overflow to
    inf - inf: no posterior exists, and a prior-like belief with log-likelihood 0 would be a
    silent wrong answer."""
    X, _ = data
    row = [1.7e308, 1.7e308]
    with np.errstate(all="ignore"):
        scores = models["logistic"].behaviour_.output_model.estimator_.decision_function(
            np.array([row]))
    assert not np.isfinite(scores).all()  # the premise: the scores do overflow
    for answer in (_online(models[name], X, row), _batch(models[name], X, row)):
        assert isinstance(answer, ValueError)
        assert "non-finite" in str(answer)
