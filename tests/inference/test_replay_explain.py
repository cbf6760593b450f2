"""``replay --explain``: the evidence of every frame in the replayed table.

The columns are the automaton's own explanation of the rows the observer saw:
they add up to the margin of the state over the runner-up, and equal the
batch explanation of the same rows through the pipeline.
"""

import numpy as np
import pandas as pd
import pytest
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.cli import main
from skautomata.datasets import make_quantisation_demo
from skautomata.inference import replay_log, save_model


@pytest.fixture(scope="module")
def model_and_log():
    X, y = make_quantisation_demo(1200, random_state=3)
    X = pd.DataFrame(X, columns=["a", "b"])
    model = make_pipeline(OptimisedQuantiser(),
                          StochasticAutomatonClassifier(output_model="independent"))
    model.fit(X[:900], y[:900])
    log = X[900:].reset_index(drop=True).assign(time=0.1 * np.arange(300),
                                                tour=np.repeat([0, 1], 150))
    return model, log


def test_the_evidence_adds_up_and_is_the_batch_explanation(model_and_log):
    model, log = model_and_log
    table = replay_log(model, log, sequence="tour", explain=True)
    evidence = table.filter(regex="^evidence_")
    assert list(evidence.columns) == ["evidence_transitions", "evidence_a", "evidence_b"]
    np.testing.assert_allclose(evidence.sum(axis=1), table["margin"], atol=1e-9)
    levels = model[0].transform(log[["a", "b"]])
    batch = model[-1].explain(levels, sequence_ids=log["tour"].to_numpy(), leave_out=False)
    np.testing.assert_allclose(table["margin"], batch.margin, atol=1e-12)
    np.testing.assert_array_equal(table["runner_up"], batch.classes[batch.runner_up])
    np.testing.assert_array_equal(table["state"], batch.classes[batch.leader])
    # without the option the table is as before
    plain = replay_log(model, log, sequence="tour")
    assert "margin" not in plain and not plain.filter(regex="^evidence_").shape[1]
    pd.testing.assert_frame_equal(plain, table[plain.columns])


def test_the_command_writes_the_evidence_columns(model_and_log, tmp_path):
    model, log = model_and_log
    path = save_model(model, tmp_path / "model.npz")
    log.to_csv(tmp_path / "log.csv", index=False)
    out = tmp_path / "belief.csv"
    assert main(["replay", str(path), str(tmp_path / "log.csv"), "--sequence", "tour",
                 "--explain", "--out", str(out), "--quiet"]) == 0
    table = pd.read_csv(out)
    np.testing.assert_allclose(table.filter(regex="^evidence_").sum(axis=1), table["margin"],
                               atol=1e-9)
