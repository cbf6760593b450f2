"""The data sets of the main job: the built-in orchard table or the user's, the real sequences.

The default run compares the methods on the orchard table, then on the shared
real sequences (wall-following, occupancy) cut into blocks of rows; each table
is decimated to a fixed number of rows unless ``--full``.
"""

from __future__ import annotations

import dataclasses

from ._data import (
    BenchmarkData,
    UserDataError,
    check_table,
    load_default_table,
    ordinal,
    read_csv_table,
)
from ._methods import DEFAULT_METHODS

#: Column roles of the built-in orchard table, tried in order.
_DEFAULT_ROLES = {"target": ("zone", "state", "target"),
                  "sequence": ("tour", "tour_id", "sequence", "sequence_id"),
                  "input": ("motion", "moving", "input", "u")}

#: Real sequences of the default run: folder -> rows per block of the sequence protocol
#: (at the recording's own time step; the blocks shrink with the rows when decimated).
REAL_DATA = {"wall_following": 500, "occupancy": 1000}

#: Rows kept of each table in the default run (every k-th row, a coarser time step), so that
#: the main job fits a coffee break; ``--full`` keeps every row. The orchard keeps the paper's
#: 2,281 frames (one tour in the paper; here every 6th frame of six tours).
DEFAULT_MAX_ROWS = {"orchard": 2281, "wall_following": 2728, "occupancy": 3500}

#: Built-in methods left out of the real sequences in the default and quick runs (``--full``
#: and ``--methods`` run them): the paper's comparison of four SVM kernels is the orchard
#: table's; on the real sequences the linear and RBF SVMs stay, and what filtering adds to a
#: frame classifier is measured on HistGradientBoosting (``hgb_over_time``). The model
#: selector fits its four candidates on three folds of every training fold (on the
#: wall-following table about 14 times the fit time of ``hgb``): the orchard's run shows it.
REAL_DATA_LEFT_OUT = ("svm_poly3", "svm_sigmoid", "svm_rbf_over_time", "selector")


def _default_data(args):
    table = load_default_table()
    if table is None:
        raise UserDataError("the built-in orchard table (skautomata.datasets."
                            "load_orchard_signals) is not available; pass --data FILE.csv "
                            "--target COL")
    frame, signals = table
    cols = list(frame.columns)

    def pick(role, given):
        if given is not None:
            return given
        return next((c for c in _DEFAULT_ROLES[role] if c in cols), None)

    target = pick("target", args.target)
    if target is None:
        raise UserDataError(f"cannot tell the target column of the built-in table ({cols}); "
                            "pass --target")
    sequence = pick("sequence", args.sequence)
    inp = pick("input", args.input)
    columns = args.columns or ([c for c in signals if c not in args.drop] or None)
    data = check_table(frame, target=target, sequence=sequence, input=inp,
                       columns=columns, drop=args.drop, name="built-in orchard table")
    return dataclasses.replace(data, orchard=True)


def _still_value(args, data):
    """The input value meaning "standing still": ``--still``, else the smallest value.

    ``None`` without an input column.
    """
    if data.input_values is None:
        if args.still is not None:
            raise UserDataError("--still needs an input column (--input)")
        return None
    import numpy as np

    levels = np.unique(data.input_values)
    if args.still is None:
        return levels[0]
    match = [v for v in levels if str(v) == args.still]
    if not match:
        raise UserDataError(f"--still {args.still!r} is not a value of the input column "
                            f"(values: {', '.join(map(str, levels))})")
    return match[0]


def _still_level(data, still_value):
    """Position of the still value among the sorted input values (-1: none left)."""
    if still_value is None:
        return 0
    import numpy as np

    where = np.flatnonzero(np.unique(data.input_values) == still_value)
    return int(where[0]) if where.size else -1


def _real_data(name, args):
    """A shared real sequence as :class:`BenchmarkData`, or ``(None, reason)``."""
    import numpy as np

    from skautomata.datasets import get_data_home

    from ._protocols import fixed_size_blocks

    block = REAL_DATA[name]
    try:
        if name == "wall_following":
            from skautomata.datasets import load_wall_following

            b = load_wall_following()
            X, y, files = b.data, np.asarray(b.target).astype(str), None
            what = "UCI wall-following robot (24 ultrasonic ranges, 4 actions)"
        else:
            from skautomata.datasets import load_occupancy

            b = load_occupancy(subset="all")
            X, y, files = b.data, b.target, b.sequence_ids
            what = ("UCI occupancy detection (5 signals, occupied or not; the three files as "
                    "separate recordings)")
    except (ValueError, OSError) as exc:  # absent and not downloadable (offline), unreadable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return None, f"{name} skipped: not available in {get_data_home()} ({first[:200]})"
    n = len(y)
    X = np.asarray(X, dtype=float)
    step = 1
    max_rows = _max_rows(args, name)
    if max_rows is not None and n > max_rows:
        step = int(np.ceil(n / max_rows))  # every step-th row: a coarser time step
        keep = np.arange(0, n, step)
        X, y, files = X[keep], y[keep], None if files is None else files[keep]
    block = max(2, block // step)
    blocks = fixed_size_blocks(len(y), block, sequence_ids=files)
    rows = f"{len(y):,} rows" + (f" (every {ordinal(step)} of {n:,})" if step > 1 else "")
    data = BenchmarkData(X=X, y=y, sequence_ids=blocks, input_values=None,
                         feature_names=list(b.feature_names),
                         name=f"{what}: {rows}, contiguous blocks of {block} rows as sequences")
    return data, ""


def _max_rows(args, name):
    """Rows kept of data set ``name`` (``None``: all): --max-rows, quick 500, full all, else
    :data:`DEFAULT_MAX_ROWS` (a user's table: all)."""
    if args.max_rows is not None:
        return args.max_rows
    if args.quick:
        return 500
    if args.full:
        return None
    return DEFAULT_MAX_ROWS.get(name)


def _orchard_or_user_data(args):
    if args.data is None:
        return _default_data(args)
    if args.target is None:
        raise UserDataError("--data needs --target COL (the column of state labels)")
    return read_csv_table(args.data, target=args.target, sequence=args.sequence,
                          input=args.input, columns=args.columns, drop=args.drop)


def default_method_names(folder, args):
    """The built-in methods a data set of the run gets when ``--methods`` is not given.

    All of :data:`DEFAULT_METHODS`, except on the real sequences in the default and quick
    runs, which leave out :data:`REAL_DATA_LEFT_OUT`; ``None`` when ``--methods`` decides.

    Examples
    --------
    >>> from skautomata.benchmark import default_method_names
    >>> from skautomata.cli import build_parser
    >>> args = build_parser().parse_args(["benchmark"])
    >>> "svm_sigmoid" in default_method_names("orchard", args)
    True
    >>> "svm_sigmoid" in default_method_names("occupancy", args)
    False
    """
    if args.methods is not None:
        return None
    if folder in REAL_DATA and not args.full:
        return [m for m in DEFAULT_METHODS if m not in REAL_DATA_LEFT_OUT]
    return list(DEFAULT_METHODS)
