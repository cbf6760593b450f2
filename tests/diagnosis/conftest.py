import warnings

import pytest

from skautomata.datasets import load_orchard_signals
from skautomata.diagnosis import fit_on_sequences
from skautomata.orchard import make_orchard_pipeline


def orchard_pipeline(output_weight=1.0):
    """The user guide's diagnosis pipeline: every zone change allowed while moving."""
    return make_orchard_pipeline(adjacency=None, output_weight=output_weight)


@pytest.fixture(scope="session")
def orchard():
    """The built-in table and the user guide's pipeline fitted on tours 1-5 (weight 1 and auto)."""
    data = load_orchard_signals(as_frame=True)
    X = data.data.assign(moving=data.moving)
    y, ids = data.target.to_numpy(), data.sequence_id
    train = ids != 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = fit_on_sequences(orchard_pipeline(), X[train], y[train], ids[train])
        model_auto = fit_on_sequences(orchard_pipeline("auto"), X[train], y[train], ids[train])
    return {"data": data, "X": X, "y": y, "ids": ids, "train": train, "model": model,
            "model_auto": model_auto}
