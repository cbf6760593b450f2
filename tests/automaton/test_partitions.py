"""A table in partitions (chunks, a Dask DataFrame) fits the model of the whole table."""

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.linear_model import LogisticRegression

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import fit_partitioned
from skautomata.datasets import load_orchard_signals
from skautomata.orchard import make_orchard_pipeline


@pytest.fixture(scope="module")
def orchard():
    data = load_orchard_signals(as_frame=True)
    frame = data.frame.drop(columns=["season", "frame", "time", "speed"])
    return frame.iloc[:6000].reset_index(drop=True)  # three tours and part of a fourth


def _whole(pipeline, frame):
    X = frame.drop(columns=["zone", "tour_id"])
    return clone(pipeline).fit(X, frame["zone"].to_numpy(),
                               stochasticautomatonclassifier__sequence_ids=frame["tour_id"])


def _same(a, b, frame):
    X = frame.drop(columns=["zone", "tour_id"])
    ids = frame["tour_id"].to_numpy()
    np.testing.assert_allclose(a[-1].transition_matrix_, b[-1].transition_matrix_, atol=1e-12)
    np.testing.assert_allclose(_proba(a, X, ids), _proba(b, X, ids), atol=1e-12)


def _proba(model, X, ids):
    return model[-1].predict_proba(model[:-1].transform(X), sequence_ids=ids)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_chunks_that_cut_tours_fit_the_whole_table(orchard, output_model):
    pipeline = make_orchard_pipeline(output_weight=0.3, temporal_strength=1.0,
                                     output_model=output_model)
    chunks = [orchard.iloc[i:i + 700] for i in range(0, len(orchard), 700)]  # cuts every tour
    seen = []

    class Counter:
        def update(self, n):
            seen.append(n)

    model = fit_partitioned(clone(pipeline), chunks, target="zone", sequence="tour_id",
                            sample_size=len(orchard), progress=Counter())
    assert len(seen) == len(chunks)
    _same(model, _whole(pipeline, orchard), orchard)


def test_interleaved_sequences_within_and_across_chunks(rng):
    n = 3000
    z = np.repeat(rng.integers(0, 3, n // 30), 30)
    table = pd.DataFrame({"w": np.where(rng.random(n) < 0.7, z, rng.integers(0, 3, n)),
                          "v": rng.integers(0, 2, n), "z": z,
                          "seq": np.tile([4, 1, 7], n // 3)})  # three interleaved sequences
    automaton = StochasticAutomatonClassifier(output_weight=1.0, input_features=["v"])
    chunks = (table.iloc[i:i + 401] for i in range(0, n, 401))
    model = fit_partitioned(clone(automaton), chunks, target="z", sequence="seq",
                            sample_size=500)
    whole = clone(automaton).fit(table[["w", "v"]], z, sequence_ids=table["seq"])
    np.testing.assert_allclose(model.transition_matrix_, whole.transition_matrix_, atol=1e-12)
    np.testing.assert_allclose(model.predict_proba(table[["w", "v"]]),
                               whole.predict_proba(table[["w", "v"]]), atol=1e-12)


def test_dask_partitions_on_a_local_cluster_fit_the_whole_table(orchard):
    dd = pytest.importorskip("dask.dataframe")
    distributed = pytest.importorskip("distributed")
    pipeline = make_orchard_pipeline(output_weight=0.3, temporal_strength=1.0)
    table = dd.from_pandas(orchard, npartitions=5, sort=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster):
        model = fit_partitioned(clone(pipeline), table, target="zone", sequence="tour_id",
                                sample_size=10 * len(orchard))
    _same(model, _whole(pipeline, orchard), orchard)


def test_what_cannot_be_fitted_in_partitions_is_refused(rng):
    table = pd.DataFrame({"w": rng.integers(0, 3, 100), "z": rng.integers(0, 2, 100)})
    with pytest.raises(TypeError, match="StochasticAutomatonClassifier"):
        fit_partitioned(LogisticRegression(), [table], target="z")
    with pytest.raises(ValueError, match="target column 'zone'"):
        fit_partitioned(StochasticAutomatonClassifier(), [table], target="zone")
    with pytest.raises(ValueError, match="no rows"):
        fit_partitioned(StochasticAutomatonClassifier(), [], target="z")
    over_lr = StochasticAutomatonClassifier(output_model=LogisticRegression())
    with pytest.raises(ValueError, match="identified from counts"):
        fit_partitioned(over_lr, [table.astype(float)], target="z")
