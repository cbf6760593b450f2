"""Threads over sequences give exactly the results of one thread."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skautomata import StochasticAutomatonClassifier
from skautomata.automaton import IndependentOutputModel, JointOutputModel
from skautomata._core.parallel import sequence_chunks


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 50), min_size=1, max_size=30), st.integers(1, 8))
def test_chunks_are_runs_of_whole_sequences_covering_all(lengths, n_chunks):
    starts = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    chunks = sequence_chunks(starts, n_chunks)
    assert chunks[0][0] == 0 and chunks[-1][1] == len(lengths)
    assert all(a < b for a, b in chunks) and len(chunks) <= n_chunks
    assert all(b == c for (_, b), (c, _) in zip(chunks[:-1], chunks[1:]))


@pytest.fixture(scope="module")
def many_sequences():
    rng = np.random.default_rng(3)
    lengths = rng.integers(1, 4000, 60)
    n = int(lengths.sum())
    y = np.repeat(rng.integers(0, 4, n // 40 + 1), 40)[:n]
    X = np.where(rng.random((n, 3)) < 0.7, y[:, None], rng.integers(0, 4, (n, 3)))
    X[20000::997, 0] = 9  # values never seen in training (the first 20,000 rows)
    ids = np.repeat(rng.permutation(60), lengths)
    return X, y, ids


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_n_jobs_gives_the_results_of_one_thread(many_sequences, output_model):
    X, y, ids = many_sequences
    mask = np.ones((4, 4), dtype=bool)
    mask[0, 3] = mask[3, 0] = False  # impossible observations: restarts in some sequences
    pure = {"joint": JointOutputModel, "independent": IndependentOutputModel}[output_model]
    model = StochasticAutomatonClassifier(output_model=pure(pseudocount=0.0), output_weight=0.5,
                                          transition_mask=mask, transition_bias=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the mask forbids transitions of the labels
        model.fit(X[:20000], y[:20000])
    results = {}
    for n_jobs in (1, 2, 3, -1):
        model.set_params(n_jobs=n_jobs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # unseen symbols, recoveries: the same in each
            results[n_jobs] = (model.filter(X, sequence_ids=ids),
                               model.predict_proba_smoothed(X, sequence_ids=ids),
                               model.predict_viterbi(X, sequence_ids=ids))
    assert results[1][0].recovered.any()
    for n_jobs in (2, 3, -1):
        (f1, s1, v1), (f, s, v) = results[1], results[n_jobs]
        np.testing.assert_array_equal(f.proba, f1.proba)
        np.testing.assert_array_equal(f.log_likelihood, f1.log_likelihood)
        np.testing.assert_array_equal(f.mode, f1.mode)
        np.testing.assert_array_equal(s, s1)
        np.testing.assert_array_equal(v, v1)


def test_n_jobs_over_a_classifier_and_the_unseen_warning(many_sequences):
    """Frames built per thread: a classifier's per-step log scale joins up, and the share
    of unseen tuples is that of all steps."""
    from sklearn.linear_model import LogisticRegression

    from skautomata.automaton import UnseenSymbolWarning

    X, y, ids = many_sequences
    Xf = X.astype(float) + np.random.default_rng(0).normal(0, 0.3, X.shape)
    model = StochasticAutomatonClassifier(output_model=LogisticRegression(), output_weight=0.7)
    model.fit(Xf[:20000], y[:20000])
    one = model.set_params(n_jobs=1).filter(Xf, sequence_ids=ids)
    two = model.set_params(n_jobs=2).filter(Xf, sequence_ids=ids)
    np.testing.assert_array_equal(one.proba, two.proba)
    np.testing.assert_array_equal(one.log_likelihood, two.log_likelihood)
    joint = StochasticAutomatonClassifier(output_weight=1.0).fit(X[:20000] % 2, y[:20000])
    wide = np.random.default_rng(1).integers(0, 50, X.shape)  # mostly unseen tuples
    for n_jobs in (1, 2):
        with pytest.warns(UnseenSymbolWarning, match="never seen in training"):
            joint.set_params(n_jobs=n_jobs).predict_proba(wide, sequence_ids=ids)


@pytest.mark.parametrize("output_model", ["joint", "independent"])
def test_n_jobs_scores_the_held_out_folds_of_auto_as_one_thread(many_sequences, output_model):
    """fit(n_jobs=2): the folds of the "auto" choices identified and scored on threads, every
    held-out log-loss and choice as with one thread."""
    X, y, ids = many_sequences
    fitted = [StochasticAutomatonClassifier(output_model=output_model, n_jobs=n_jobs, cv=4)
              .fit(X, y, sequence_ids=ids) for n_jobs in (1, 2)]
    names = ["output_weight_", "temporal_strength_", "output_weight_log_loss_",
             "temporal_strength_log_loss_"]
    if output_model == "joint":
        names += ["joint_smoothing_", "joint_smoothing_log_loss_"]
    for name in names:
        np.testing.assert_array_equal(getattr(fitted[1], name), getattr(fitted[0], name))
    np.testing.assert_array_equal(fitted[1].predict_proba(X, sequence_ids=ids),
                                  fitted[0].predict_proba(X, sequence_ids=ids))
