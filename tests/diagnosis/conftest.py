import warnings

import numpy as np
import pytest
from sklearn.compose import ColumnTransformer
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.datasets import load_orchard_signals
from skautomata.diagnosis._model import fit_model


def orchard_pipeline(output_weight=1.0):
    data = load_orchard_signals()
    quantise = ColumnTransformer([("levels", OptimisedQuantiser(), list(data.feature_names))],
                                 remainder="passthrough",
                                 verbose_feature_names_out=False).set_output(transform="pandas")
    still = np.eye(4, dtype=bool)
    automaton = StochasticAutomatonClassifier(
        input_features=["moving"], output_weight=output_weight,
        transition_mask=np.stack([still, np.ones((4, 4), bool)]))
    return make_pipeline(quantise, automaton)


@pytest.fixture(scope="session")
def orchard():
    """The built-in table and the README pipeline fitted on tours 1-5 (output weight 1 and auto)."""
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    y, ids = data.target.to_numpy(), data.sequence_id
    train = ids != 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fit_model(orchard_pipeline(), X[train], y[train], ids[train])
        model_auto = fit_model(orchard_pipeline("auto"), X[train], y[train], ids[train])
    return dict(data=data, X=X, y=y, ids=ids, train=train, model=model, model_auto=model_auto)
