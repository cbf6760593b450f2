"""Fitting on a table in partitions: chunks read one at a time, or a Dask DataFrame on a cluster.

The counting automaton's statistics add up, so a table need never be in
memory at once: each partition is counted on its own (on a Dask worker, or
chunk after chunk) and the counts are summed. A sequence that runs on from
one partition into the next gets its boundary transition counted from the
two rows at the cut. The steps before the automaton in a Pipeline (the
quantiser) are fitted on a sample.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from sklearn.pipeline import Pipeline

from .._sequences import sequence_layout
from .._atomic import restored_on_failure
from .classifier import StochasticAutomatonClassifier


def _split_model(model):
    """(head or None, automaton): the steps before the automaton, and the automaton."""
    if isinstance(model, Pipeline):
        head, last = (model[:-1] if len(model) > 1 else None), model[-1]
    else:
        head, last = None, model
    if not isinstance(last, StochasticAutomatonClassifier):
        raise TypeError("fit_partitioned fits a StochasticAutomatonClassifier or a Pipeline "
                        f"ending in one, got {type(last).__name__}")
    return head, last


def _columns(frame, target, sequence):
    if target not in frame.columns:
        raise ValueError(f"target column {target!r} is not a column of the table "
                         f"(columns: {list(frame.columns)})")
    if sequence is not None and sequence not in frame.columns:
        raise ValueError(f"sequence column {sequence!r} is not a column of the table")
    drop = [target] + ([sequence] if sequence is not None else [])
    ids = None if sequence is None else frame[sequence].to_numpy()
    return frame.drop(columns=drop), frame[target].to_numpy(), ids


def _summary(head, automaton, frame, target, sequence):
    """A partition's counts and the first and last row of each of its sequences."""
    X, y, ids = _columns(frame, target, sequence)
    if head is not None:
        X = head.transform(X)
    spec = automaton._output_spec()
    X, y, layout = automaton._training_rows(X, y, ids, spec, reset=False)
    y_code = automaton._label_codes(y)
    mask = automaton._mask(automaton.n_inputs_, len(automaton.classes_))
    counts = automaton._continued_counts(spec, X, y_code, layout, mask, None)
    return (counts, automaton._first_rows(X, y_code, layout),
            automaton._last_rows(X, y_code, layout))


def _boundary(automaton, before, first):
    """Counts of the transitions from the last rows of one partition into the next one's
    first rows, where their sequence ids agree (the start counted twice taken away)."""
    labels, X, y_code = first
    if len(labels) == 0:
        return None
    spec = automaton._output_spec()
    mask = automaton._mask(automaton.n_inputs_, len(automaton.classes_))
    layout = sequence_layout(labels, len(labels))
    joined = automaton._continued_counts(spec, X, y_code, layout, mask, before)
    return joined + -automaton._continued_counts(spec, X, y_code, layout, mask, None)


def _sample_of(data, sample_size, random_state):
    """Up to ``sample_size`` rows of a Dask DataFrame, drawn at random."""
    n = int(data.shape[0].compute())
    if n == 0:
        raise ValueError("the table has no rows")
    frac = min(1.0, sample_size / n)
    return data.sample(frac=frac, random_state=random_state).compute() if frac < 1 \
        else data.compute()


def fit_partitioned(model, data, *, target, sequence=None, classes=None, sample_size=100_000,
                    random_state=0, progress=None):
    """Fit an automaton (or a Pipeline ending in one) on a table in partitions.

    Parameters
    ----------
    model : StochasticAutomatonClassifier or Pipeline
        Its automaton must count (``output_model="joint"`` or
        ``"independent"``). The steps before it are fitted on a sample.
    data : dask.dataframe.DataFrame or iterable of pandas.DataFrame
        The table, partitions (or chunks, e.g. ``pandas.read_csv(...,
        chunksize=...)``) in time order: a sequence's rows in time order
        within a partition, and a sequence may run on into the next
        partition (but not come back after a partition without it: that is
        a ValueError naming the sequence and the partitions). A chunk must
        be a non-empty DataFrame (else an error naming it); one DataFrame
        or array is not an iterable of chunks (a TypeError). A Dask
        DataFrame's partitions are counted on its cluster (the scheduler
        of the active ``distributed.Client``, else Dask's default), in
        parallel; chunks are counted one after another, never
        more than one (and the sample) in memory.
    target : str
        Column of the state labels.
    sequence : str, default=None
        Column of sequence ids; ``None``: the whole table is one sequence.
    classes : array-like, default=None
        Every state label; by default those of the sample (a Dask DataFrame:
        all labels of the table, computed).
    sample_size : int, default=100_000
        Rows (a positive whole number) on which the steps before the automaton are fitted and the
        input ranges are learnt: drawn at random from a Dask DataFrame, the
        first rows of an iterable of chunks. An input value outside the
        sample's range is refused (a 3-D ``transition_mask`` fixes the range).
    random_state : int, default=0
        Seed of the sample.
    progress : object with ``update(n)``, default=None
        Told of every chunk counted (e.g. a tqdm bar).

    Returns
    -------
    model
        Fitted, or, when anything raises (a chunk that fails to read, a bad
        chunk), left exactly as it was before the call. Equal to
        ``model.fit`` on the whole table in memory (with its leading steps
        fitted on the same sample) at a fixed ``output_weight``; ``"auto"`` choices are made as by
        :meth:`StochasticAutomatonClassifier.partial_fit`.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from skautomata import StochasticAutomatonClassifier
    >>> from skautomata.automaton import fit_partitioned
    >>> rng = np.random.default_rng(0)
    >>> z = np.repeat(rng.integers(0, 2, 300), 20)
    >>> table = pd.DataFrame({"w": np.where(rng.random(6000) < 0.8, z, 1 - z), "z": z})
    >>> chunks = (table[i:i + 1000] for i in range(0, 6000, 1000))
    >>> model = fit_partitioned(StochasticAutomatonClassifier(output_weight=1.0), chunks,
    ...                         target="z")
    >>> whole = StochasticAutomatonClassifier(output_weight=1.0).fit(table[["w"]], z)
    >>> bool(np.allclose(model.transition_matrix_, whole.transition_matrix_))
    True
    """
    head, automaton = _split_model(model)
    if isinstance(sample_size, bool) or not isinstance(sample_size, (int, np.integer)) or \
            sample_size < 1:
        raise ValueError(f"sample_size must be a positive whole number of rows, got "
                         f"{sample_size!r}")
    steps = [model] + (list(model) if isinstance(model, Pipeline) else [])
    with restored_on_failure(*steps):
        if hasattr(data, "to_delayed") and hasattr(data, "npartitions"):
            return _fit_dask(model, head, automaton, data, target, sequence, classes,
                             sample_size, random_state, progress)
        return _fit_chunks(model, head, automaton, data, target, sequence, classes,
                           sample_size, progress)


def _checked_chunks(data):
    """The chunks of ``data``, each a non-empty DataFrame, numbered from 0."""
    if isinstance(data, (pd.DataFrame, pd.Series, np.ndarray)):
        raise TypeError(f"data must be a Dask DataFrame or an iterable of pandas DataFrames "
                        f"(chunks), got one {type(data).__name__}: pass [table] for a single "
                        "chunk, or use fit on a table in memory")
    try:
        chunks = iter(data)
    except TypeError:
        raise TypeError("data must be a Dask DataFrame or an iterable of pandas DataFrames "
                        f"(chunks), got {type(data).__name__}") from None
    for k, chunk in enumerate(chunks):
        if not isinstance(chunk, pd.DataFrame):
            raise TypeError(f"data: chunk {k} is a {type(chunk).__name__}, not a pandas "
                            "DataFrame")
        if len(chunk) == 0:
            raise ValueError(f"data: chunk {k} has no rows")
        yield chunk


def _fit_chunks(model, head, automaton, data, target, sequence, classes, sample_size,
                progress):
    chunks = _checked_chunks(data)
    buffered, rows = [], 0
    for chunk in chunks:
        buffered.append(chunk)
        rows += len(chunk)
        if rows >= sample_size:
            break
    if not buffered:
        raise ValueError("the table has no rows")
    sample = pd.concat(buffered).iloc[:sample_size]
    _start(head, automaton, sample, target, sequence, classes)
    automaton.__dict__.pop("_tail", None)
    # a generator: each chunk is read and counted only when the one before is done
    _join(automaton, (_summary(head, automaton, chunk, target, sequence)
                      for chunk in _chain(buffered, chunks)), progress)
    return model


def _chain(buffered, rest):
    while buffered:
        yield buffered.pop(0)  # let go of each buffered chunk once it is counted
    yield from rest


def _add(total, *parts):
    for part in parts:
        if part is not None:
            total = part if total is None else total + part
    return total


def _start(head, automaton, sample, target, sequence, classes):
    """Fit the leading steps on the sample and set up the automaton's states and inputs."""
    X, y, ids = _columns(sample, target, sequence)
    if head is not None:
        X = head.fit_transform(X, y)
    classes = np.unique(y) if classes is None else classes
    automaton.__dict__.pop("_counts", None)
    automaton.partial_fit(X, y, sequence_ids=ids, classes=classes)


def _check_rejoin(seen, labels, k):
    """Refuse a sequence that comes back after a partition without it.

    Only the cut from one partition into the next is joined, so the rows of
    a sequence in partitions k - 2 and k (and not k - 1) would be counted as
    two sequences where ``fit`` gathers them into one.
    """
    for label in labels.tolist():
        last = seen.get(label)
        if last is not None and last < k - 1:
            raise ValueError(f"sequence {label!r} is in partition {last} and again in "
                             f"partition {k}, but not in those between: fit_partitioned "
                             "joins a sequence only from one partition into the next; give "
                             "each sequence's rows in consecutive partitions (sort the table "
                             "by sequence, then time), or fit on the table in memory")
        seen[label] = k


def _join(automaton, summaries, progress):
    """Sum the partitions' counts in order, each cut joined to the partition before, and
    identify the automaton of the total."""
    total, before, seen = None, None, {}
    for k, (counts, first, last) in enumerate(summaries):
        _check_rejoin(seen, first[0], k)
        total = _add(total, counts, _boundary(automaton, before, first) if before else None)
        before = last
        if progress is not None:
            progress.update(1)
    automaton._tail = before
    automaton._use_counts(automaton._output_spec(), total,
                          automaton._mask(automaton.n_inputs_, len(automaton.classes_)))


def _fit_dask(model, head, automaton, data, target, sequence, classes, sample_size,
              random_state, progress):
    import dask

    if classes is None:
        classes = np.unique(data[target].unique().compute().to_numpy())
    _start(head, automaton, _sample_of(data, sample_size, random_state), target, sequence,
           classes)
    summaries = [dask.delayed(_summary)(head, automaton, part, target, sequence)
                 for part in data.to_delayed()]
    _join(automaton, dask.compute(*summaries), progress)
    return model
