"""The orchard pipeline and its model file that the replay tests run logs through.

Imported by the replay test modules (``from orchard_replay import ...``), whose
tests then take ``table``, ``fitted`` and ``model_file`` as fixtures, and
``window_fitted`` and ``window_model_file``: a pipeline of window features in
front of the automaton over a frame classifier, and its model file.
"""

import pytest
import sklearn
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline

from skautomata.datasets import load_orchard_signals
from skautomata.inference import save_model
from skautomata import StochasticAutomatonClassifier
from skautomata.orchard import make_orchard_pipeline
from skautomata.preprocessing import WindowFeatures

COLUMNS = ["y_gp", "y_o", "y_ls", "y_fs", "y_vp", "moving"]


@pytest.fixture(scope="module")
def table():
    data = load_orchard_signals(as_frame=True)
    return data.frame.assign(moving=data.moving, tour=data.sequence_id)


@pytest.fixture(scope="module")
def fitted(table):
    """The orchard pipeline fitted on tours 1-5."""
    train = table[table.tour != 0]
    model = make_orchard_pipeline(adjacency=None, output_weight=1.0)
    model.fit(train[COLUMNS], train.zone,
              stochasticautomatonclassifier__sequence_ids=train.tour)
    return model


@pytest.fixture(scope="module")
def model_file(fitted, tmp_path_factory):
    return save_model(fitted, tmp_path_factory.mktemp("model") / "orchard.npz")


@pytest.fixture(scope="module")
def window_fitted(table):
    """Window features of the orchard signals, then the automaton over a frame classifier,
    fitted on tours 1-5 (the ids routed, so no window runs across two tours)."""
    train = table[table.tour != 0]
    model = make_pipeline(
        WindowFeatures(windows=(4, 12), statistics=("mean", "std", "max", "ewm")),
        StochasticAutomatonClassifier(
            output_model=HistGradientBoostingClassifier(max_iter=15, random_state=0),
            output_weight=1.0))
    with sklearn.config_context(enable_metadata_routing=True):
        model.fit(train[COLUMNS], train.zone, sequence_ids=train.tour)
    return model


@pytest.fixture(scope="module")
def window_model_file(window_fitted, tmp_path_factory):
    return save_model(window_fitted, tmp_path_factory.mktemp("model") / "windows.npz")
