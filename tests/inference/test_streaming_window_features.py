"""The observer steps a pipeline with window features one raw row at a time.

The features of row k need the rows before it in its sequence: the observer
keeps them in the transformer's ring buffers, which a reset restarts, and
gives exactly the batch pipeline's beliefs.
"""

import numpy as np
import pytest
import sklearn
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from skautomata import StochasticAutomatonClassifier
from skautomata.inference import RecursiveObserver
from skautomata.preprocessing import WindowFeatures


def _trees():
    """A frame classifier that takes the NaN of the first rows' undefined statistics."""
    return HistGradientBoostingClassifier(max_iter=10, random_state=0)


@pytest.fixture(scope="module")
def tours():
    rng = np.random.default_rng(7)
    y = np.repeat(rng.integers(0, 3, 30), 20)
    X = rng.normal(y[:, None] * np.array([1.0, -0.5]), 1.5, (len(y), 2))
    ids = np.repeat(np.arange(6), 100)
    return X, y, ids


@pytest.mark.parametrize("middle", [False, True])
def test_online_equals_the_batch_pipeline_sequence_by_sequence(tours, middle):
    X, y, ids = tours
    steps = [WindowFeatures(windows=(3, 8), statistics=("mean", "std", "diff", "ewm"))]
    if middle:
        steps.append(StandardScaler())
    steps.append(StochasticAutomatonClassifier(output_model=_trees(),
                                               output_weight=0.5))
    with sklearn.config_context(enable_metadata_routing=True):
        pipe = make_pipeline(*steps).fit(X, y, sequence_ids=ids)
        batch = pipe.predict_proba(X, sequence_ids=ids)
    observer = RecursiveObserver(pipe)
    for s in np.unique(ids):
        observer.reset()
        rows = np.flatnonzero(ids == s)
        online = np.vstack([observer.update(X[k]).copy() for k in rows])
        np.testing.assert_allclose(online, batch[rows], rtol=0, atol=1e-12)


def test_without_a_reset_the_next_tour_continues_the_windows(tours):
    X, y, ids = tours
    with sklearn.config_context(enable_metadata_routing=True):
        pipe = make_pipeline(WindowFeatures(windows=(4,)),
                             StochasticAutomatonClassifier(output_model=_trees(),
                                                           output_weight=1.0))
        pipe.fit(X, y, sequence_ids=ids)
    observer = RecursiveObserver(pipe)
    online = np.vstack([observer.update(row).copy() for row in X[:200]])
    # two tours fed as one: the batch pipeline on one sequence of those rows
    with sklearn.config_context(enable_metadata_routing=True):
        as_one = pipe.predict_proba(X[:200], sequence_ids=np.zeros(200))
    np.testing.assert_allclose(online, as_one, rtol=0, atol=1e-12)


def test_a_value_that_is_not_a_number_names_its_column(tours):
    X, y, ids = tours
    import pandas as pd

    frame = pd.DataFrame(X, columns=["speed", "height"])
    automaton = StochasticAutomatonClassifier(output_model=_trees(), output_weight=1.0)
    observer = RecursiveObserver(automaton.fit(frame, y))
    with pytest.raises(ValueError, match="'height' is 'abc', not a number"):
        observer.update(pd.Series({"speed": 1.0, "height": "abc"}))
    with pytest.raises(ValueError, match="column 1 is 'abc', not a number"):
        RecursiveObserver(automaton.fit(X, y)).update([1.0, "abc"])
