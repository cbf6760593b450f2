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
        partition. A Dask DataFrame's partitions are counted on its cluster
        (the scheduler of the active ``distributed.Client``, else Dask's
        default), in parallel; chunks are counted one after another, never
        more than one (and the sample) in memory.
    target : str
        Column of the state labels.
    sequence : str, default=None
        Column of sequence ids; ``None``: the whole table is one sequence.
    classes : array-like, default=None
        Every state label; by default those of the sample (a Dask DataFrame:
        all labels of the table, computed).
    sample_size : int, default=100_000
        Rows on which the steps before the automaton are fitted and the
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
        Fitted, equal to ``model.fit`` on the whole table in memory (with
        its leading steps fitted on the same sample) at a fixed
        ``output_weight``; ``"auto"`` choices are made as by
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
    if hasattr(data, "to_delayed") and hasattr(data, "npartitions"):
        return _fit_dask(model, head, automaton, data, target, sequence, classes, sample_size,
                         random_state, progress)
    chunks = iter(data)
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


def _join(automaton, summaries, progress):
    """Sum the partitions' counts in order, each cut joined to the partition before, and
    identify the automaton of the total."""
    total, before = None, None
    for counts, first, last in summaries:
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
