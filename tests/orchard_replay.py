"""The orchard pipeline and its model file that the replay tests run logs through.

Imported by the replay test modules (``from orchard_replay import ...``), whose
tests then take ``table``, ``fitted`` and ``model_file`` as fixtures.
"""

import pytest

from skautomata.datasets import load_orchard_signals
from skautomata.inference import save_model
from skautomata.orchard import make_orchard_pipeline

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
