"""A fit, partial_fit or fit_partitioned that raises leaves the previous model as it was."""

import numpy as np
import pandas as pd
import pytest
from sklearn.pipeline import make_pipeline

from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
from skautomata.automaton import fit_partitioned


@pytest.fixture(scope="module")
def table():
    rng = np.random.default_rng(0)
    z = np.repeat(rng.integers(0, 3, 300), 20)
    return pd.DataFrame({"w": np.where(rng.random(6000) < 0.8, z, (z + 1) % 3),
                         "v": rng.normal(z, 1.0), "z": z,
                         "s": np.repeat(np.arange(30), 200)})


def _chunks(table, size=1000, columns=("w", "z", "s")):
    table = table[list(columns)]
    return [table[i:i + size] for i in range(0, len(table), size)]


def _proba(model, table):
    return model.predict_proba(table[["w"]], sequence_ids=table.s)


def test_a_failed_fit_keeps_the_previous_model(table):
    model = StochasticAutomatonClassifier().fit(table[["w"]], table.z, sequence_ids=table.s)
    before, attributes = _proba(model, table), set(vars(model))
    with pytest.raises(ValueError):
        model.fit(table[["w"]].assign(w=-1.5), table.z, sequence_ids=table.s)
    with pytest.raises(ValueError):
        model.fit(table[["w"]], table.z, sequence_ids=np.r_[np.nan, table.s[1:]])
    np.testing.assert_array_equal(_proba(model, table), before)
    assert set(vars(model)) == attributes


def test_a_failed_partial_fit_keeps_the_previous_model(table):
    model = StochasticAutomatonClassifier(output_weight=1.0)
    model.partial_fit(table[["w"]][:3000], table.z[:3000], sequence_ids=table.s[:3000],
                      classes=[0, 1, 2])
    before = _proba(model, table)
    with pytest.raises(ValueError):  # a label not among the classes
        model.partial_fit(table[["w"]][3000:], table.z[3000:] + 5,
                          sequence_ids=table.s[3000:])
    np.testing.assert_array_equal(_proba(model, table), before)
    # and the next good batch continues from the model before the failure
    model.partial_fit(table[["w"]][3000:], table.z[3000:], sequence_ids=table.s[3000:])
    whole = StochasticAutomatonClassifier(output_weight=1.0).fit(table[["w"]], table.z,
                                                                 sequence_ids=table.s)
    np.testing.assert_allclose(_proba(model, table), _proba(whole, table), atol=1e-12)


def _failing(chunks, after):
    for k, chunk in enumerate(chunks):
        if k == after:
            raise OSError("the disk went away")
        yield chunk


@pytest.mark.parametrize("after", [1, 3])
def test_a_failing_chunk_generator_keeps_the_previous_model(table, after):
    model = fit_partitioned(StochasticAutomatonClassifier(output_weight=1.0), _chunks(table),
                            target="z", sequence="s", sample_size=1500)
    before, attributes = _proba(model, table), dict(vars(model))
    with pytest.raises(OSError, match="went away"):
        fit_partitioned(model, _failing(_chunks(table.iloc[::-1]), after), target="z",
                        sequence="s", sample_size=1500)
    np.testing.assert_array_equal(_proba(model, table), before)
    assert vars(model).keys() == attributes.keys()
    assert all(vars(model)[k] is v for k, v in attributes.items())


def test_a_failing_pipeline_fit_keeps_its_quantiser(table):
    pipe = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier(output_weight=1.0))
    fit_partitioned(pipe, _chunks(table, columns=("v", "z", "s")), target="z", sequence="s",
                    sample_size=2000)
    X = table[["v"]]
    before, cuts = pipe.predict_proba(X, sequence_ids=table.s), pipe[0].bin_edges_
    shifted = table[["v", "z", "s"]].assign(v=table.v * 10)
    with pytest.raises(OSError):
        fit_partitioned(pipe, _failing(_chunks(shifted, columns=("v", "z", "s")), 4),
                        target="z", sequence="s", sample_size=2000)
    np.testing.assert_array_equal(pipe.predict_proba(X, sequence_ids=table.s), before)
    assert pipe[0].bin_edges_ is cuts


def test_a_sequence_coming_back_later_is_refused_naming_it(table):
    t = table[["w", "z", "s"]]
    chunks = [t[:100], t[200:300], t[100:200]]  # sequence 0, then 1, then 0
    with pytest.raises(ValueError, match=r"sequence 0 is in partition 0 and again in "
                                         r"partition 2"):
        fit_partitioned(StochasticAutomatonClassifier(output_weight=1.0), chunks,
                        target="z", sequence="s")


def test_consecutive_partitions_equal_fit_on_the_concatenated_table(table):
    # sequence 0 across partitions 0-1, sequence 1 across 1-2, and interleaved rows within one
    t = table[["w", "z", "s"]]
    chunks = [t[:150], pd.concat([t[150:200], t[200:260]]), t[260:400]]
    model = fit_partitioned(StochasticAutomatonClassifier(output_weight=1.0), chunks,
                            target="z", sequence="s")
    joined = pd.concat(chunks)
    whole = StochasticAutomatonClassifier(output_weight=1.0).fit(joined[["w"]], joined.z,
                                                                 sequence_ids=joined.s)
    np.testing.assert_allclose(_proba(model, table), _proba(whole, table), atol=1e-12)


@pytest.mark.parametrize("data, match", [
    (lambda t: t, "got one DataFrame"), (lambda t: t.to_numpy(), "got one ndarray"),
    (lambda t: [t[:100], t[:0]], "chunk 1 has no rows"),
    (lambda t: [t[:100], t[["w"]].to_numpy()], "chunk 1 is a ndarray"),
    (lambda t: 5, "got int")])
def test_data_that_is_not_chunks_is_refused(table, data, match):
    model = StochasticAutomatonClassifier(output_weight=1.0)
    with pytest.raises((TypeError, ValueError), match=match):
        fit_partitioned(model, data(table[["w", "z", "s"]]), target="z", sequence="s")
    assert "behaviour_" not in vars(model)


@pytest.mark.parametrize("size", [2.5, -5, 0, True, "100"])
def test_a_bad_sample_size_is_refused(table, size):
    with pytest.raises(ValueError, match="sample_size"):
        fit_partitioned(StochasticAutomatonClassifier(output_weight=1.0), _chunks(table),
                        target="z", sequence="s", sample_size=size)
