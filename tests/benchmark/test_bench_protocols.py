"""The two 5x2 protocols."""

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin

from skautomata.benchmark import contiguous_blocks, paper_splits, sequence_splits


def test_paper_splits_partition_and_stratify():
    y = np.array([0] * 40 + [1] * 20 + [2] * 10)
    splits = paper_splits(y, n_repeats=5, random_state=1)
    assert len(splits) == 10
    for r in range(5):
        a, b = splits[2 * r], splits[2 * r + 1]
        np.testing.assert_array_equal(a.train, b.test)
        assert sorted(np.concatenate([a.train, a.test]).tolist()) == list(range(70))
        assert np.all(np.diff(a.test) > 0)  # time order
        np.testing.assert_array_equal(np.bincount(y[a.test]), [20, 10, 5])
    assert not np.array_equal(splits[0].test, splits[2].test)


def test_sequence_splits_keep_sequences_whole():
    ids = np.repeat(np.arange(12), 7)
    splits, kind = sequence_splits(ids, len(ids), n_repeats=5, random_state=0)
    assert kind == "sequences" and len(splits) == 10
    for s in splits:
        assert not set(ids[s.train]) & set(ids[s.test])
        assert len(s.train) + len(s.test) == len(ids)
    assert len({tuple(s.test) for s in splits}) > 2  # the seeds differ


def test_blocks_are_contiguous_when_sequences_are_few():
    ids = np.array([0] * 30 + [1] * 20)
    groups, kind = contiguous_blocks(ids, 50, n_blocks=10)
    assert kind == "blocks"
    for g in np.unique(groups):
        rows = np.flatnonzero(groups == g)
        assert np.all(np.diff(rows) == 1) and len(set(ids[rows])) == 1
    assert len(np.unique(groups)) == 10


def test_sequence_repetitions_are_distinct_partitions():
    ids = np.repeat(np.arange(6), 5)  # six sequences: ten partitions into 3 + 3
    splits, kind = sequence_splits(ids, 30, n_repeats=5, random_state=0)
    parts = {frozenset(ids[s.test]) for s in splits[::2]}
    assert kind == "sequences" and len(parts) == 5
    # only three partitions of four sequences into 2 + 2: they are reused in turn
    ids4 = np.repeat(np.arange(4), 5)
    splits4, _ = sequence_splits(ids4, 20, n_repeats=5, min_sequences=4)
    parts4 = [frozenset(frozenset(ids4[s.test]) for s in splits4[2 * r:2 * r + 2])
              for r in range(5)]
    assert len(set(parts4)) == 3 and parts4[3] == parts4[0] and parts4[4] == parts4[1]


SEEN = []


class _SequenceSpy(ClassifierMixin, BaseEstimator):
    """Predicts the training class frequencies; records the sequence ids it is given."""

    def fit(self, X, y, sequence_ids=None):
        SEEN.append(("fit", np.asarray(y).size, np.asarray(sequence_ids).copy()))
        self.classes_, counts = np.unique(y, return_counts=True)
        self.prior_ = counts / counts.sum()
        return self

    def predict_proba(self, X, sequence_ids=None):
        SEEN.append(("predict", len(X), np.asarray(sequence_ids).copy()))
        return np.tile(self.prior_, (len(X), 1))

    def predict(self, X, sequence_ids=None):
        return self.classes_[np.argmax(self.predict_proba(X, sequence_ids), axis=1)]


def test_sequence_protocol_on_few_sequences_gives_each_block_its_own_id():
    from skautomata.benchmark import run_benchmark

    rng = np.random.default_rng(0)
    n = 200
    ids = np.array([7] * 120 + [3] * 80)  # two sequences: cut into blocks
    X, y = rng.normal(size=(n, 2)), np.arange(n) // 25 % 2
    SEEN.clear()
    res = run_benchmark(X, y, sequence_ids=ids, methods=[_SequenceSpy()], protocol="sequence",
                        n_repeats=1, verbose=False)
    assert res.meta["sequence_protocol_groups"] == "blocks"
    blocks, _ = contiguous_blocks(ids, n)
    calls = [c for c in SEEN if c[1] < n]  # the folds' calls (not a warm-up on all rows)
    assert calls
    seen_ids = set()
    for _, size, given in calls:
        assert size == len(given)
        seen_ids |= set(np.unique(given).tolist())
    # every id given is a block, never one of the original two sequence ids
    assert seen_ids <= set(np.unique(blocks).tolist()) and len(seen_ids) == 10
