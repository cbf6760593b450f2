"""The linear-chain CRF baseline: learns a two-state chain, reads sequences by their ids,
and without its optional extra says which one to install."""

import sys
import warnings

import numpy as np
import pytest

from skautomata.benchmark import LinearChainCRFClassifier, make_methods, run_benchmark

pytest.importorskip("sklearn_crfsuite")


def _two_state(n_sequences, length, seed):
    """Two states in runs of 20-60 rows; the signal's mean says the state, with much noise,
    so that a row alone is often wrong and the chain helps."""
    rng = np.random.default_rng(seed)
    X, y, ids = [], [], []
    for s in range(n_sequences):
        state, states = int(rng.integers(2)), []
        while len(states) < length:
            states += [state] * int(rng.integers(20, 60))
            state = 1 - state
        states = np.array(states[:length])
        signal = np.where(states == 1, 1.0, -1.0) + rng.normal(scale=1.5, size=length)
        noise = rng.normal(size=length)
        X.append(np.column_stack([signal, noise]))
        y.append(np.where(states == 1, "on", "off"))
        ids.append(np.full(length, s))
    return np.vstack(X), np.concatenate(y), np.concatenate(ids)


@pytest.fixture(scope="module")
def two_state():
    return _two_state(8, 200, seed=0), _two_state(4, 200, seed=1)


def test_crf_beats_chance_and_a_single_row(two_state):
    (X, y, ids), (Xt, yt, idt) = two_state
    crf = LinearChainCRFClassifier().fit(X, y, sequence_ids=ids)
    assert crf.classes_.tolist() == ["off", "on"]
    proba = crf.predict_proba(Xt, sequence_ids=idt)
    assert proba.shape == (len(yt), 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    accuracy = crf.score(Xt, yt, sequence_ids=idt)
    # a row on its own (the sign of the signal) is right about 75 % of the time
    row_alone = np.mean(np.where(Xt[:, 0] > 0, "on", "off") == yt)
    assert accuracy > 0.85 > row_alone
    assert (crf.predict(Xt, sequence_ids=idt) == crf.classes_[proba.argmax(axis=1)]).all()
    # the marginals are offline: the last rows of a sequence change the first ones
    head = crf.predict_proba(Xt[:50], sequence_ids=idt[:50])
    assert not np.allclose(head, proba[:50])


def _interleaving(ids, seed):
    """A random order of the rows in which each sequence's rows stay in time order."""
    perm = np.random.default_rng(seed).permutation(len(ids))
    for s in np.unique(ids):
        pos = np.flatnonzero(ids[perm] == s)
        perm[pos] = np.sort(perm[pos])
    return perm


def test_interleaved_sequence_ids_equal_contiguous(two_state):
    (X, y, ids), (Xt, yt, idt) = two_state
    rows = _interleaving(ids, 3)
    assert (np.diff(ids[rows]) != 0).sum() > 100  # really interleaved
    contiguous = LinearChainCRFClassifier().fit(X, y, sequence_ids=ids)
    mixed = LinearChainCRFClassifier().fit(X[rows], y[rows], sequence_ids=ids[rows])
    np.testing.assert_allclose(mixed.predict_proba(X[rows], ids[rows]),
                               contiguous.predict_proba(X, ids)[rows], atol=1e-9)
    test_rows = _interleaving(idt, 4)
    np.testing.assert_allclose(contiguous.predict_proba(Xt[test_rows], idt[test_rows]),
                               contiguous.predict_proba(Xt, idt)[test_rows], atol=1e-9)


def test_nan_is_a_missing_indicator_feature():
    y = np.tile(np.repeat([0, 1], 30), 4)
    X = np.where(y == 1, 1.0, 0.0)[:, None] + np.random.default_rng(0).normal(0, 0.1, (240, 1))
    X[(y == 1) & (np.arange(240) % 3 == 0), 0] = np.nan  # missing only in state 1
    crf = LinearChainCRFClassifier().fit(X, y, sequence_ids=np.repeat(np.arange(4), 60))
    proba = crf.predict_proba(np.array([[np.nan]]))
    assert np.isfinite(proba).all() and proba[0, 1] > 0.5


def test_missing_extra_names_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "sklearn_crfsuite", None)  # import fails
    X, y = np.zeros((4, 1)), np.array([0, 1, 0, 1])
    with pytest.raises(ImportError, match=r"pip install skautomata\[crf\]"):
        LinearChainCRFClassifier().fit(X, y)
    with pytest.warns(UserWarning, match=r"method crf skipped: .*pip install skautomata\[crf\]"):
        methods = make_methods(["crf", "adaboost"])
    assert [m.name for m in methods] == ["adaboost"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_benchmark(np.arange(40.0)[:, None], np.repeat([0, 1], 20),
                            methods=["crf", "adaboost"], protocol="paper", n_repeats=1,
                            verbose=False)
    assert list(res.methods) == ["adaboost"]


def test_crf_method_is_offline_and_sequence():
    (crf,) = make_methods(["crf"])
    assert crf.offline and crf.sequence and not crf.over_time
    assert crf.info().offline and crf.nan_handling == "indicator"
