"""The two 5x2 cross-validation protocols of the benchmark.

``paper``
    The paper's (Sec. 4.2.2): rows split by random sampling into two halves,
    five times (stratified on the class). Neighbouring time steps land on both
    sides, so the score is optimistic for any model of smooth signals; the
    test rows are handed to sequence models in time order within their
    sequence.
``sequence``
    Sequence-aware: whole sequences (or, when there are fewer than six,
    contiguous blocks of rows) go to one side, with five seeds of
    ``GroupKFold(2, shuffle=True)``. No neighbour of a test row is trained on.
``blocked``
    The same on long recordings cut into contiguous blocks of a fixed number
    of rows (:func:`blocked_splits`); each block is then its own sequence
    for the sequence models.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.model_selection import GroupKFold, RepeatedStratifiedKFold

from .._sequences import sequence_layout


@dataclass(frozen=True)
class Split:
    """One train/test split of a protocol.

    Attributes
    ----------
    protocol : str
        ``"paper"`` or ``"sequence"``.
    repeat, fold : int
        Repetition (0..n_repeats-1) and fold (0 or 1).
    train, test : ndarray of int
        Row indices, ascending (hence time order inside each sequence).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark import Split
    >>> Split("paper", 0, 1, np.array([0, 2]), np.array([1, 3])).test.tolist()
    [1, 3]
    """

    protocol: str
    repeat: int
    fold: int
    train: np.ndarray
    test: np.ndarray


def paper_splits(y, *, n_repeats=5, random_state=0):
    """The paper's protocol: ``n_repeats`` x stratified random 2-fold CV.

    Parameters
    ----------
    y : array-like of shape (n_samples,)
        Labels (for stratification).
    n_repeats : int, default=5
        Repetitions of the 2-fold split.
    random_state : int, default=0
        Seed of :class:`~sklearn.model_selection.RepeatedStratifiedKFold`.

    Returns
    -------
    splits : list of Split
        ``2 * n_repeats`` splits with sorted indices.

    Examples
    --------
    >>> from skautomata.benchmark import paper_splits
    >>> s = paper_splits([0, 1] * 10, n_repeats=5, random_state=0)
    >>> len(s), len(s[0].train), len(s[0].test)
    (10, 10, 10)
    """
    y = np.asarray(y)
    cv = RepeatedStratifiedKFold(n_splits=2, n_repeats=n_repeats, random_state=random_state)
    out = []
    for k, (tr, te) in enumerate(cv.split(np.zeros((len(y), 1)), y)):
        out.append(Split("paper", k // 2, k % 2, np.sort(tr), np.sort(te)))
    return out


def contiguous_blocks(sequence_ids, n_samples, *, min_sequences=6, n_blocks=10):
    """Group ids: whole sequences, or contiguous blocks when sequences are few.

    Parameters
    ----------
    sequence_ids : array-like of shape (n_samples,) or None
        Sequence of every row (``None``: one sequence).
    n_samples : int
        Number of rows.
    min_sequences : int, default=6
        With at least this many sequences, each sequence is one group.
    n_blocks : int, default=10
        Otherwise every sequence is cut into
        ``ceil(n_blocks / n_sequences)`` contiguous blocks of (almost) equal
        length.

    Returns
    -------
    groups : ndarray of int of shape (n_samples,)
        Group of every row.
    kind : str
        ``"sequences"`` or ``"blocks"``.

    Examples
    --------
    >>> from skautomata.benchmark import contiguous_blocks
    >>> g, kind = contiguous_blocks(None, 8, n_blocks=4)
    >>> g.tolist(), kind
    ([0, 0, 1, 1, 2, 2, 3, 3], 'blocks')
    """
    layout = sequence_layout(sequence_ids, n_samples)
    n_seq = layout.n_sequences
    groups = np.empty(n_samples, dtype=np.int64)
    if n_seq >= min_sequences:
        for s in range(n_seq):
            groups[layout.order[layout.starts[s]:layout.starts[s + 1]]] = s
        return groups, "sequences"
    per_seq = int(np.ceil(n_blocks / max(n_seq, 1)))
    g = 0
    for s in range(n_seq):
        rows = layout.order[layout.starts[s]:layout.starts[s + 1]]
        for chunk in np.array_split(rows, min(per_seq, max(len(rows), 1))):
            groups[chunk] = g
            g += 1
    return groups, "blocks"


def sequence_splits(sequence_ids, n_samples, *, n_repeats=5, random_state=0, min_sequences=6,
                    n_blocks=10):
    """Sequence-aware protocol: ``n_repeats`` distinct partitions by shuffled GroupKFold(2).

    Seeds ``random_state, random_state + 1, ...`` of
    ``GroupKFold(2, shuffle=True)`` are tried in turn and a seed whose
    partition of the groups repeats an earlier one is skipped, so the
    repetitions are distinct whenever enough partitions exist (with six
    sequences there are ten); otherwise partitions are reused in turn.

    Parameters
    ----------
    sequence_ids : array-like of shape (n_samples,) or None
        Sequence of every row (``None``: one sequence in row order).
    n_samples : int
        Number of rows.
    n_repeats : int, default=5
        Repetitions (distinct partitions).
    random_state : int, default=0
        Base seed.
    min_sequences, n_blocks : int, default=6, 10
        See :func:`contiguous_blocks`.

    Returns
    -------
    splits : list of Split
        ``2 * n_repeats`` splits with sorted indices.
    kind : str
        ``"sequences"`` or ``"blocks"``: what was kept whole.

    Examples
    --------
    >>> from skautomata.benchmark import sequence_splits
    >>> s, kind = sequence_splits(None, 100, n_repeats=5, random_state=0)
    >>> len(s), kind, len(s[0].train) + len(s[0].test)
    (10, 'blocks', 100)
    """
    groups, kind = contiguous_blocks(sequence_ids, n_samples, min_sequences=min_sequences,
                                     n_blocks=n_blocks)
    X0 = np.zeros((n_samples, 1))
    found, seen = [], set()
    for seed in range(random_state, random_state + _MAX_SEEDS):
        cv = GroupKFold(n_splits=2, shuffle=True, random_state=seed)
        folds = [(np.sort(tr), np.sort(te)) for tr, te in cv.split(X0, groups=groups)]
        key = frozenset(tuple(np.unique(groups[te])) for _, te in folds)
        if key not in seen:
            seen.add(key)
            found.append(folds)
        if len(found) == n_repeats:
            break
    while len(found) < n_repeats:  # fewer distinct partitions than repetitions
        found.append(found[len(found) % len(seen)])
    out = []
    for r, folds in enumerate(found):
        for f, (tr, te) in enumerate(folds):
            out.append(Split("sequence", r, f, tr, te))
    return out, kind


_MAX_SEEDS = 1000


def fixed_size_blocks(n_samples, block_size, *, sequence_ids=None):
    """Cut time-ordered rows into contiguous blocks of ``block_size`` rows.

    Blocks never straddle two sequences: every sequence is cut on its own,
    from its first row, and its last block holds the remaining
    ``len(sequence) % block_size`` rows when that is not zero.

    Parameters
    ----------
    n_samples : int
        Number of rows.
    block_size : int
        Rows per block (at least 1).
    sequence_ids : array-like of shape (n_samples,), default=None
        Sequence of every row (``None``: one sequence in row order). Rows of
        a sequence are taken in row order.

    Returns
    -------
    blocks : ndarray of int of shape (n_samples,)
        Block of every row, numbered 0, 1, ... in order of first appearance
        of the sequences (an id usable as ``sequence_ids``).

    Examples
    --------
    >>> from skautomata.benchmark import fixed_size_blocks
    >>> fixed_size_blocks(7, 3).tolist()
    [0, 0, 0, 1, 1, 1, 2]
    >>> fixed_size_blocks(5, 2, sequence_ids=["a", "a", "a", "b", "b"]).tolist()
    [0, 0, 1, 2, 2]
    """
    block_size = int(block_size)
    if block_size < 1:
        raise ValueError(f"block_size must be at least 1, got {block_size}")
    layout = sequence_layout(sequence_ids, n_samples)
    blocks = np.empty(n_samples, dtype=np.int64)
    first = 0
    for s in range(layout.n_sequences):
        rows = layout.order[layout.starts[s]:layout.starts[s + 1]]
        local = np.arange(len(rows)) // block_size
        blocks[rows] = first + local
        first += int(local[-1]) + 1 if len(rows) else 0
    return blocks


def blocked_splits(n_samples, block_size, *, sequence_ids=None, n_repeats=5, random_state=0):
    """Blocked 5x2 cross-validation of a long recording.

    The rows are cut into contiguous blocks of ``block_size`` rows
    (:func:`fixed_size_blocks`); the blocks are split into two halves by
    ``GroupKFold(2, shuffle=True, random_state=seed)`` for ``n_repeats``
    seeds (a seed that repeats an earlier partition is skipped, as in
    :func:`sequence_splits`); each half is trained on and tested on in turn.
    Sequence models should get ``sequence_ids=blocks[rows]``: each block is
    its own sequence, so that no transition is counted across the cut
    between two blocks that are not neighbours in the training half.

    Parameters
    ----------
    n_samples : int
        Number of rows.
    block_size : int
        Rows per block.
    sequence_ids : array-like of shape (n_samples,), default=None
        Separate recordings; blocks never straddle two of them.
    n_repeats : int, default=5
        Repetitions (distinct partitions of the blocks).
    random_state : int, default=0
        Base seed.

    Returns
    -------
    splits : list of Split
        ``2 * n_repeats`` splits (protocol ``"blocked"``) with sorted row
        indices; the test rows of a fold are the training rows of the other.
    blocks : ndarray of int of shape (n_samples,)
        Block of every row.

    Examples
    --------
    >>> from skautomata.benchmark import blocked_splits
    >>> splits, blocks = blocked_splits(5456, 500, random_state=0)
    >>> len(splits), int(blocks.max()) + 1, splits[0].protocol
    (10, 11, 'blocked')
    >>> sorted(set(blocks[splits[0].test]) & set(blocks[splits[0].train]))
    []
    """
    blocks = fixed_size_blocks(n_samples, block_size, sequence_ids=sequence_ids)
    if blocks.max(initial=-1) < 1:
        raise ValueError(f"blocked cross-validation needs at least 2 blocks; {n_samples} rows "
                         f"in blocks of {block_size} give {blocks.max(initial=-1) + 1}")
    splits, _ = sequence_splits(blocks, n_samples, n_repeats=n_repeats,
                                random_state=random_state, min_sequences=1)
    out = [Split("blocked", s.repeat, s.fold, s.train, s.test) for s in splits]
    return out, blocks
