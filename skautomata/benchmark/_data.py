"""Loading and checking the benchmark's table (built-in or a user's CSV)."""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd


class UserDataError(ValueError):
    """A problem with the user's table, reported as one line without traceback.

    Examples
    --------
    >>> from skautomata.benchmark import UserDataError
    >>> isinstance(UserDataError("column 'zone' not found"), ValueError)
    True
    """


@dataclass
class BenchmarkData:
    """The table split into what the benchmark needs.

    Attributes
    ----------
    X : ndarray of shape (n_samples, n_signals)
        Continuous signals (NaN allowed).
    y : ndarray of shape (n_samples,)
        State labels.
    sequence_ids : ndarray of shape (n_samples,) or None
        Sequence of every row.
    input_values : ndarray of shape (n_samples,) or None
        Discrete input column.
    feature_names : list of str
    name : str
        Description for the report.
    orchard : bool, default=False
        The table is the paper's orchard (its zones, signals and motion): the
        report then checks the paper's findings on it.

    Examples
    --------
    >>> import pandas as pd
    >>> from skautomata.benchmark import check_table
    >>> df = pd.DataFrame({"s": [0.1, 0.2, 0.3, 0.4], "z": [1, 1, 2, 2], "tour": [0, 0, 1, 1]})
    >>> data = check_table(df, target="z", sequence="tour")
    >>> data.feature_names, data.sequence_ids.tolist()
    (['s'], [0, 0, 1, 1])
    """

    X: np.ndarray
    y: np.ndarray
    sequence_ids: np.ndarray | None
    input_values: np.ndarray | None
    feature_names: list
    name: str
    orchard: bool = False


def _record_lines(path):
    """The line of the file (1-based) on which each data record of a CSV file starts.

    Read as :func:`pandas.read_csv` reads it: blank lines are skipped (before
    the header too) and a quoted field may span several lines.
    """
    starts, line = [], 1
    with open(path, newline="", encoding="utf-8", errors="replace") as f:
        reader = csv.reader(f)
        for record in reader:
            if any(field.strip() for field in record):
                starts.append(line)
            line = reader.line_num + 1
    return starts[1:]  # the first record is the header


def _where(frame, label, from_file):
    """Where row ``label`` of ``frame`` is: its line in the CSV file, else its index label."""
    if from_file:
        pos = int(frame.index.get_loc(label))
        if not isinstance(from_file, bool):
            lines = _record_lines(from_file)
            if pos < len(lines):
                return f"line {lines[pos]} of the file"
        return f"line {pos + 2} of the file"  # 1-based, the header is line 1
    return f"row {label}"


def check_table(frame, *, target, sequence=None, input=None, columns=None, drop=None,
                name="table", from_file=False):
    """Check a table and cut it into signals, labels, sequences and input.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table, rows in time order within each sequence.
    target : str
        Column of state labels.
    sequence : str, default=None
        Column of sequence ids (``None``: one sequence in row order).
    input : str, default=None
        Column of the discrete input (e.g. motion); never quantised.
    columns : list of str, default=None
        Signal columns; ``None``: every other column.
    drop : list of str, default=None
        Columns to ignore.
    name : str, default="table"
        Name used in messages.
    from_file : bool or path-like, default=False
        ``frame`` was read from a CSV file with a header line: messages then
        name the line of the file (1-based) instead of the row's index label.
        Given the file's path, the line is found in the file (blank lines
        and quoted fields over several lines counted); ``True`` assumes one
        row per line after the header.

    Returns
    -------
    data : BenchmarkData

    Raises
    ------
    UserDataError
        With a one-line message naming the problem.

    Examples
    --------
    >>> import pandas as pd
    >>> from skautomata.benchmark import UserDataError, check_table
    >>> df = pd.DataFrame({"a": [0.1, 0.2, 0.3, 0.4], "z": [1, 1, 2, 2]})
    >>> check_table(df, target="z").X.shape
    (4, 1)
    >>> try:
    ...     check_table(df.assign(z=[1, 1, 1, 2]), target="z")
    ... except UserDataError as error:
    ...     print(error)  # doctest: +ELLIPSIS
    class 2 of target column 'z' has only 1 sample; ...
    """
    cols = list(frame.columns)
    for role, col in (("target", target), ("sequence", sequence), ("input", input)):
        if col is not None and col not in cols:
            raise UserDataError(f"{role} column {col!r} not found in {name} "
                                f"(columns: {', '.join(map(str, cols))})")
    drop = list(drop or [])
    for c in drop + list(columns or []):
        if c not in cols:
            raise UserDataError(f"column {c!r} not found in {name} "
                                f"(columns: {', '.join(map(str, cols))})")
    special = {target, sequence, input}
    # the labels must never be a feature: not as the input, nor among the signal columns
    if input is not None and input == target:
        raise UserDataError(f"the input column {input!r} is the target column: the labels "
                            "would be given to every method as a feature")
    if sequence is not None and sequence == target:
        raise UserDataError(f"the sequence column {sequence!r} is the target column")
    leaked = [c for c in (columns or []) if c in (target, sequence)]
    if leaked:
        raise UserDataError(f"--columns names {', '.join(map(repr, leaked))}, the target or "
                            "sequence column: a signal column must be neither")
    feats = list(columns) if columns else [c for c in cols if c not in special and c not in drop]
    if not feats:
        raise UserDataError(f"{name} has no signal columns besides the target/sequence/input")
    if len(frame) < 4:
        raise UserDataError(f"{name} has {len(frame)} rows; the 2-fold protocols need at least 4")
    for c in feats:
        if not pd.api.types.is_numeric_dtype(frame[c]) or pd.api.types.is_bool_dtype(frame[c]):
            conv = pd.to_numeric(frame[c], errors="coerce")
            bad = frame[c][conv.isna() & frame[c].notna()]
            if len(bad):
                where = _where(frame, bad.index[0], from_file)
                raise UserDataError(f"signal column {c!r} is not numeric ({where}: "
                                    f"{str(bad.iloc[0])[:40]!r}); drop it with --drop {c}")
    X = frame[feats].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    if np.isinf(X).any():
        c = feats[int(np.flatnonzero(np.isinf(X).any(axis=0))[0])]
        raise UserDataError(f"signal column {c!r} contains infinite values")
    y_col = frame[target]
    if y_col.isna().any():
        where = _where(frame, y_col.index[y_col.isna()][0], from_file)
        raise UserDataError(f"target column {target!r} has {int(y_col.isna().sum())} missing "
                            f"value(s) (first at {where})")
    y = y_col.to_numpy()
    if y.dtype.kind == "O":
        y = y.astype(str)
    classes, counts = np.unique(y, return_counts=True)
    classes = [c.item() if hasattr(c, "item") else c for c in classes]
    if len(classes) < 2:
        raise UserDataError(f"target column {target!r} has a single class ({classes[0]!r})")
    if counts.min() < 2:
        c = classes[int(np.argmin(counts))]
        raise UserDataError(f"class {c!r} of target column {target!r} has only "
                            f"{counts.min()} sample; every class needs at least 2 (one per fold)")
    seq = None if sequence is None else _complete_column(frame, sequence, "sequence", from_file)
    inp = None
    if input is not None:
        inp = _complete_column(frame, input, "input", from_file)
        if len(np.unique(inp)) > 50:
            raise UserDataError(f"input column {input!r} has {len(np.unique(inp))} distinct "
                                "values; it must be discrete (at most 50 levels)")
    return BenchmarkData(X=X, y=y, sequence_ids=seq, input_values=inp,
                         feature_names=[str(c) for c in feats], name=name)


def _complete_column(frame, name, role, from_file=False):
    """Column ``name`` as an array (strings for object columns); missing values are an error."""
    s = frame[name]
    if s.isna().any():
        raise UserDataError(f"{role} column {name!r} has missing values "
                            f"(first at {_where(frame, s.index[s.isna()][0], from_file)})")
    values = s.to_numpy()
    return values.astype(str) if values.dtype.kind == "O" else values


def read_csv_table(path, **kwargs):
    """Read a user's CSV and :func:`check_table` it.

    Parameters
    ----------
    path : str or Path
        CSV file with a header line.
    **kwargs
        ``target``, ``sequence``, ``input``, ``columns``, ``drop``.

    Returns
    -------
    data : BenchmarkData

    Raises
    ------
    UserDataError
        Missing, empty or unparsable file, or any problem of :func:`check_table`.

    Examples
    --------
    >>> import tempfile, os
    >>> from skautomata.benchmark import read_csv_table
    >>> path = os.path.join(tempfile.mkdtemp(), "t.csv")
    >>> _ = open(path, "w").write("a,b,z\\n1,2,x\\n2,3,x\\n3,4,y\\n4,5,y\\n")
    >>> read_csv_table(path, target="z").feature_names
    ['a', 'b']
    """
    try:
        frame = pd.read_csv(path)
    except FileNotFoundError:
        raise UserDataError(f"data file {str(path)!r} not found") from None
    except pd.errors.EmptyDataError:
        raise UserDataError(f"data file {str(path)!r} is empty") from None
    except (pd.errors.ParserError, UnicodeDecodeError, IsADirectoryError, PermissionError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserDataError(f"cannot read {str(path)!r} as CSV: {msg}") from None
    if not isinstance(frame.index, pd.RangeIndex) or frame.index.start != 0:
        frame = frame.reset_index(drop=True)  # so that row k is line k + 2 of the file
    return check_table(frame, name=str(path), from_file=path, **kwargs)


def load_default_table():
    """The built-in orchard signal table, or ``None`` when it is not available.

    Returns
    -------
    table : tuple of (pandas.DataFrame, list of str) or None
        The whole table and the names of its signal columns.
    """
    try:
        from skautomata.datasets import load_orchard_signals
    except ImportError:
        return None
    data = load_orchard_signals(as_frame=True)
    frame = getattr(data, "frame", None)
    if not isinstance(frame, pd.DataFrame):
        return None
    return frame, list(getattr(data, "feature_names", []))


def decimate(data, max_rows, *, still=None):
    """Keep every k-th row so that at most ``max_rows`` remain (quick runs).

    A kept row stands for the whole interval up to the next kept row of its
    sequence, so its input value must keep "standing still forbids a change
    of state" true at the coarser step: the robot is still in the interval
    only if it was still at every row of it. Otherwise the kept row's input
    is its own value when that is not the still value, else the first
    moving value of the interval ("moving if moved at all"). The rule looks
    only at which value means still, so recoding the input column (still
    coded as 0 or as 1) gives the same decimated data.

    Parameters
    ----------
    data : BenchmarkData
    max_rows : int
    still : scalar, default=None
        The input value meaning "standing still"; ``None``: the smallest
        input value (the command line's default).

    Returns
    -------
    data : BenchmarkData
        Same sequences and time order, coarser time step.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.benchmark._data import BenchmarkData, decimate
    >>> d = BenchmarkData(X=np.zeros((6, 1)), y=np.zeros(6), sequence_ids=None,
    ...                   input_values=np.array([1, 0, 1, 1, 1, 1]), feature_names=["s"], name="t")
    >>> decimate(d, 3, still=1).input_values.tolist()   # rows 0, 2, 4; row 1 moved
    [0, 1, 1]
    """
    n = len(data.y)
    if n <= max_rows:
        return data
    step = int(np.ceil(n / max_rows))
    idx = np.arange(0, n, step)
    # keep every class represented at least twice
    y = data.y
    for c in np.unique(y):
        if np.sum(y[idx] == c) < 2:
            idx = np.union1d(idx, np.flatnonzero(y == c)[:2])
    inputs = data.input_values
    if inputs is not None:
        inputs = _interval_inputs(np.asarray(inputs), idx, data.sequence_ids, still)
    seq = None if data.sequence_ids is None else data.sequence_ids[idx]
    return dataclasses.replace(data, X=data.X[idx], y=y[idx], sequence_ids=seq,
                               input_values=inputs, name=f"{data.name} (every {ordinal(step)} row)")


def ordinal(k):
    """``2`` -> ``"2nd"``, ``6`` -> ``"6th"``, ``11`` -> ``"11th"``, ``21`` -> ``"21st"``.

    Examples
    --------
    >>> from skautomata.benchmark._data import ordinal
    >>> [ordinal(k) for k in (1, 2, 3, 4, 11, 12, 22)]
    ['1st', '2nd', '3rd', '4th', '11th', '12th', '22nd']
    """
    k = int(k)
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def _interval_inputs(inputs, idx, sequence_ids, still):
    """Input of each kept row ``idx`` for its interval (see :func:`decimate`)."""
    if still is None:
        still = np.unique(inputs)[0]
    elif not np.any(inputs == still):
        raise UserDataError(f"still value {still!r} is not a value of the input column "
                            f"(values: {', '.join(map(str, np.unique(inputs)))})")
    moved = inputs != still
    # an interval ends at the next kept row or where the sequence changes
    bounds = idx
    if sequence_ids is not None:
        seq = np.asarray(sequence_ids)
        bounds = np.union1d(idx, np.flatnonzero(seq[1:] != seq[:-1]) + 1)
    moved_in = np.logical_or.reduceat(moved, bounds)[np.searchsorted(bounds, idx)]
    out = inputs[idx].copy()
    fill = moved_in & ~moved[idx]
    if fill.any():
        moving_rows = np.flatnonzero(moved)
        out[fill] = inputs[moving_rows[np.searchsorted(moving_rows, idx[fill])]]
    return out
