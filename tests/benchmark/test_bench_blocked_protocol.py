"""The blocked 5x2 protocol: fixed-size contiguous blocks of a long recording."""

import doctest

import numpy as np
import pytest
from sklearn.model_selection import GroupKFold

from skautomata.benchmark import _protocols, blocked_splits, fixed_size_blocks


def test_fixed_size_blocks_are_contiguous_and_sized():
    blocks = fixed_size_blocks(5456, 500)
    assert blocks.max() + 1 == 11
    np.testing.assert_array_equal(np.bincount(blocks), [500] * 10 + [456])
    assert np.all(np.diff(blocks) >= 0)  # in row order
    np.testing.assert_array_equal(fixed_size_blocks(6, 6), np.zeros(6))


def test_blocks_never_straddle_sequences():
    ids = np.array(["b"] * 5 + ["a"] * 3 + ["b"] * 2)  # "b" continues after "a"
    blocks = fixed_size_blocks(len(ids), 3, sequence_ids=ids)
    # sequence "b" (rows 0-4, 8, 9) in blocks of 3 rows, then "a"
    assert blocks.tolist() == [0, 0, 0, 1, 1, 3, 3, 3, 1, 2]
    for b in np.unique(blocks):
        assert len(set(ids[blocks == b])) == 1


def test_bad_block_size():
    with pytest.raises(ValueError, match="block_size"):
        fixed_size_blocks(10, 0)
    with pytest.raises(ValueError, match="at least 2 blocks"):
        blocked_splits(10, 10)


def test_blocked_splits_are_five_two_fold_partitions_of_blocks():
    splits, blocks = blocked_splits(1234, 100, n_repeats=5, random_state=3)
    assert len(splits) == 10 and blocks.max() + 1 == 13
    assert {s.protocol for s in splits} == {"blocked"}
    for r in range(5):
        a, b = splits[2 * r], splits[2 * r + 1]
        assert (a.repeat, a.fold, b.repeat, b.fold) == (r, 0, r, 1)
        np.testing.assert_array_equal(a.train, b.test)
        np.testing.assert_array_equal(np.sort(np.concatenate([a.train, a.test])),
                                      np.arange(1234))
        assert not set(blocks[a.train]) & set(blocks[a.test])  # whole blocks
        assert np.all(np.diff(a.test) > 0)  # time order
    # the first repetition is GroupKFold(2, shuffle=True, random_state=seed)
    folds = list(GroupKFold(2, shuffle=True, random_state=3).split(
        np.zeros((1234, 1)), groups=blocks))
    np.testing.assert_array_equal(splits[0].test, np.sort(folds[0][1]))
    assert len({tuple(s.test) for s in splits}) == 10  # distinct partitions


def test_docstring_examples_run():
    result = doctest.testmod(_protocols, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
