"""Replay of a recorded log through a saved model, one frame at a time as on the robot.

A ROS bag goes through :func:`~skautomata.datasets.load_rosbag` and the
perception transformers to the signals the model takes; a CSV table holds the
signals already. Either way each row is given to a :class:`RecursiveObserver`
on its own, in time order, so the belief of a frame depends only on the frames
before it, exactly as the observer running on the vehicle would have had it.
:func:`replay_command` is the ``skautomata replay`` command around it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import warnings
import zlib
from numbers import Real
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from .._core import RecoveryMode
from .._files import atomic_write
from .._sequences import sequence_layout
from ..automaton import StochasticAutomatonClassifier
from ..datasets import SensorRecording, load_rosbag
from ..perception import SIGNAL_NAMES, PerceptionSignals
from ._front_end import chosen_model
from .model_file import load_model
from .observer import RecursiveObserver

# frames of a bag run through the perception at once (the values do not depend on it)
_CHUNK = 32
# pandas before 3 reads a float to within one unit in the last place unless asked for the
# round trip; 3 always reads what ``to_csv`` wrote, bit for bit (and deprecates the argument)
_EXACT_FLOATS = {"float_precision": "round_trip"} if int(pd.__version__.split(".")[0]) < 3 else {}


def _observer(model):
    model = chosen_model(model)
    if isinstance(model, RecursiveObserver):
        return model.reset()
    if isinstance(model, (StochasticAutomatonClassifier, Pipeline)):
        return RecursiveObserver(model)
    path = Path(model)
    if not path.is_file():
        raise ValueError(f"model file not found: {path}")
    return load_model(path)


def _feature_names(observer):
    names = observer._feature_names
    return None if names is None else list(names)


def _csv_signals(path, names, n_raw, time_column, sequence):
    try:
        table = pd.read_csv(path, **_EXACT_FLOATS)
    except (OSError, ValueError, UnicodeDecodeError, EOFError, zlib.error) as exc:
        # EOFError, zlib.error: a truncated or damaged .csv.gz
        raise ValueError(f"{path}: cannot read the CSV table ({exc})".splitlines()[0]) from None
    return _table_signals(table, names, n_raw, time_column, sequence, str(path))


def _table_signals(table, names, n_raw, time_column, sequence, source):
    """(X in the model's column order, time, sequence ids or None) of a table of signals."""
    columns = [str(c) for c in table.columns]
    table = table.set_axis(columns, axis=1)
    for role, column in (("time_column", time_column), ("sequence", sequence)):
        if column is not None and column not in columns:
            raise ValueError(f"{source}: no column {column!r} ({role}); it has {columns}")
    if time_column is None and "time" in columns:
        time_column = "time"
    if names is None:  # a model fitted on an array: every other column, in order
        names = [c for c in columns if c not in (time_column or "time", sequence)]
        if len(names) != n_raw:
            raise ValueError(f"{source}: the model takes {n_raw} unnamed columns, the table "
                             f"has {len(names)} besides time and sequence ({names})")
    missing = [n for n in names if n not in columns]
    if missing:
        raise ValueError(f"{source}: lacks the model's columns {missing} (it has {columns})")
    if len(table) == 0:
        raise ValueError(f"{source}: no rows")
    X = table[names]
    bad = [n for n in names if not pd.api.types.is_numeric_dtype(X[n])]
    if bad:
        raise ValueError(f"{source}: columns {bad} are not numeric")
    if time_column is not None:
        time = pd.to_numeric(table[time_column], errors="coerce").to_numpy(dtype=float)
        if np.isnan(time).any():
            raise ValueError(f"{source}: column {time_column!r} has missing or non-numeric "
                             f"times (row {int(np.flatnonzero(np.isnan(time))[0])})")
    else:
        time = np.arange(len(table), dtype=float)
    ids = None if sequence is None else table[sequence].to_numpy()
    if ids is not None:
        try:
            sequence_layout(ids, len(ids))
        except ValueError as exc:
            raise ValueError(f"{source}: column {sequence!r} (sequence): "
                             f"{str(exc).replace('sequence_ids ', '')}") from None
    return X.to_numpy(dtype=float), time, ids


def _perception_for(names, n_raw, perception):
    """The perception transformer giving the model's columns, and their order in its output."""
    if names is None:
        raise ValueError("the model has no column names, so the signals it takes from a "
                         f"recording are unknown (it takes {n_raw} columns); fit it on a "
                         f"DataFrame with columns among {list(SIGNAL_NAMES)} and 'moving'")
    unknown = [n for n in names if n not in SIGNAL_NAMES and n != "moving"]
    if unknown and perception is None:
        raise ValueError(f"the model takes columns {unknown} that the perception does not "
                         f"compute from a recording (it gives {list(SIGNAL_NAMES)} and "
                         "'moving')")
    if perception is None:
        perception = PerceptionSignals(signals=[n for n in SIGNAL_NAMES if n in names],
                                       add_moving="moving" in names)
    return perception


def _bag_frames(recording, names, n_raw, perception, source):
    """Yield the model's rows of the frames of ``recording``, a chunk of frames at a time."""
    perception = _perception_for(names, n_raw, perception)
    if "moving" in names and recording.moving is None:
        meta = recording.meta or {}
        why = ""
        if meta.get("n_without_odometry"):
            why = (f": {meta['n_without_odometry']} of {len(recording)} frames have no "
                   f"{'finite ' if meta.get('n_nonfinite_odometry') else ''}odometry "
                   "message within the tolerance")
            if meta.get("n_nonfinite_odometry"):
                why += f" ({meta['n_nonfinite_odometry']} messages are NaN or inf)"
        raise ValueError(f"{source}: the model takes 'moving', but the recording has no "
                         f"motion input{why} (give odom_topic; frames without odometry within "
                         "the tolerance can be left out with unmatched='drop')")
    try:
        check_is_fitted(perception)
    except NotFittedError:
        perception = clone(perception).fit(recording)
    out = [str(n) for n in perception.get_feature_names_out()]
    missing = [n for n in names if n not in out]
    if missing:
        raise ValueError(f"the perception transformer does not give the model's columns "
                         f"{missing} (it gives {out})")
    order = [out.index(n) for n in names]
    for start in range(0, len(recording), _CHUNK):
        values = np.asarray(perception.transform(recording[start:start + _CHUNK]), dtype=float)
        yield values[:, order]


def _load_log(log, names, n_raw, *, perception, time_column, sequence, bag_options):
    """(number of frames, iterator of blocks of the model's rows, time, sequence ids)."""
    if isinstance(log, pd.DataFrame):
        X, time, ids = _table_signals(log, names, n_raw, time_column, sequence, "the table")
        return len(X), iter([X]), time, ids
    path = None if isinstance(log, SensorRecording) else Path(log)
    if path is not None and not path.exists():
        raise ValueError(f"log not found: {path}")
    if path is not None and path.is_file() and (path.suffix == ".csv"
                                                or path.name.endswith(".csv.gz")):
        X, time, ids = _csv_signals(path, names, n_raw, time_column, sequence)
        return len(X), iter([X]), time, ids
    if sequence is not None or time_column is not None:
        raise ValueError("sequence and time_column apply to a table of signals, not to a "
                         "recording or a ROS bag (one sequence, timed by its scans)")
    if isinstance(log, SensorRecording):
        return len(log), _bag_frames(log, names, n_raw, perception, "the recording"), \
            np.asarray(log.time, dtype=float), None
    recording = load_rosbag(path, **(bag_options or {}))
    return len(recording), _bag_frames(recording, names, n_raw, perception, str(path)), \
        np.asarray(recording.time, dtype=float), None


def _replay_order(time, ids, source):
    """(the rows in the order replayed, where a sequence starts in that order).

    Sequence after sequence (the rows sharing an id, in order of first
    appearance, as ``sequence_ids`` everywhere in the package), each in the
    log's row order, which must be time order: a time going back within a
    sequence is refused (sorting it would silently interleave two tours of a
    log whose clock restarts).
    """
    n = len(time)
    layout = sequence_layout(ids, n)
    order = layout.order
    fresh = np.zeros(n, dtype=bool)
    fresh[layout.starts[:-1][layout.starts[:-1] < n]] = True
    t = time[order]
    back = np.flatnonzero((np.diff(t) < 0) & ~fresh[1:]) + 1
    if back.size:
        k = back[0]
        where = "" if ids is None else f" of sequence {ids[order[k]]!r}"
        hint = ("sort the rows by time" if ids is not None else
                "give the column of sequence ids (a log of several tours), or sort the rows "
                "by time")
        raise ValueError(f"{source}: the time goes back at row {int(order[k])}{where} "
                         f"(from {t[k - 1]:g} to {t[k]:g}); the log is replayed in time "
                         f"order: {hint}")
    return order, fresh


def replay_log(model, log, *, scan_topic=None, cloud_topic=None, odom_topic=None,
               perception=None, min_confidence=0.5, time_column=None, sequence=None,
               bag_options=None, progress=False, explain=False):
    """Run a saved model over a recorded log, frame by frame as the robot would.

    Parameters
    ----------
    model : str, Path, RecursiveObserver, StochasticAutomatonClassifier or Pipeline
        A model file written by :func:`save_model` (read with
        :func:`load_model`), an observer (reset first) or a fitted model.
    log : str, Path, SensorRecording or DataFrame
        A ROS bag (``.bag``, a ROS 2 bag folder, ``.db3`` or ``.mcap``), a
        ``.csv`` (or ``.csv.gz``) table of signals with the model's column
        names as columns (other columns are ignored), a recording, or a table.
        A table written by ``DataFrame.to_csv`` is read back bit for bit
        (every pandas release), so a CSV replays as the table it was made of.
    scan_topic, cloud_topic, odom_topic : str, optional
        The bag's topics (see :func:`~skautomata.datasets.load_rosbag`);
        ``odom_topic`` is needed when the model takes ``moving``.
    perception : PerceptionSignals, optional
        The transformer from the bag's frames to the model's signals; use the
        one the training table was made with (fitted) for the same signals.
        Default: ``PerceptionSignals`` giving the model's columns among
        ``y_gp, y_o, y_ls, y_fs, y_vp`` and ``moving``, with default
        parameters (a bag carries no laser labels: the default permeability
        models).
    min_confidence : float, default=0.5
        A frame whose most probable state has less probability is
        ``uncertain``. A real number in [0, 1] (NumPy numbers too).
    time_column : str, optional
        The table's time column (seconds); default: ``time`` if the table has
        one, else the row number.
    sequence : str, optional
        A column of the table naming the sequence (tour) of each row: the
        rows sharing an id are one sequence, as ``sequence_ids`` everywhere
        in the package (they need not be contiguous), and the observer
        starts afresh at each sequence. A missing id (empty, NaN) is a
        ValueError naming the row.
    bag_options : dict, optional
        More keyword arguments of ``load_rosbag`` (``tolerance``,
        ``max_range``, ``laser_height``, ...).
    progress : bool, default=False
        Show a progress bar over the frames (tqdm, on stderr).
    explain : bool, default=False
        Add the evidence of each frame
        (:meth:`~skautomata.automaton.StochasticAutomatonClassifier.explain` on
        the rows the observer saw): ``runner_up`` (the second most probable
        state), ``margin`` (log P(state) - log P(runner_up)), and for every
        term of the decomposition (``transitions``, one per signal for a
        per-signal output model, else the output model's one) a column
        ``evidence_<term>``: the nats it gives the state over the runner-up,
        the columns adding up to the margin.

    Returns
    -------
    table : pandas.DataFrame
        One row per frame in the order replayed: sequence after sequence (in
        order of first appearance), each in the log's row order, which must
        be time order (equal times are allowed; a time going back within a
        sequence is a ValueError naming the row: give ``sequence`` for a log
        of several tours whose clock restarts, or sort the rows); a bag's
        frames are in time order already. The columns: ``time``, ``frame``
        (the row of the log, or the bag's frame: 0, 1, ...), ``p_<state>`` the
        causal belief P(state | frames up to this one) for each state (in
        ``table.attrs["classes"]`` order), ``state`` (the most probable),
        ``confidence`` (its probability), ``log_likelihood`` (log P(frame's
        observation | past); ``-inf`` on an impossible frame), and the alarms:
        ``impossible`` (1 where no state could have produced the observation
        from the predicted belief and the observer recovered: restarted from
        the initial distribution or ignored the frame -- the *impossible*
        flag of :class:`~skautomata.diagnosis.ConsistencyMonitor`),
        ``uncertain`` (1 where ``confidence < min_confidence``) and
        ``alarm`` (either).

    Raises
    ------
    ValueError
        A missing or unreadable model file or log, a table lacking the
        model's columns, a bag lacking a topic, a model column the perception
        cannot give, or a row the model refuses (named by its frame).
    ImportError
        A bag without the ``rosbags`` package (the ``ros`` extra).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from sklearn.pipeline import make_pipeline
    >>> from skautomata import OptimisedQuantiser, StochasticAutomatonClassifier
    >>> from skautomata.datasets import make_quantisation_demo
    >>> from skautomata.inference import replay_log
    >>> X, y = make_quantisation_demo(600, random_state=0)
    >>> X = pd.DataFrame(X, columns=["a", "b"])
    >>> model = make_pipeline(OptimisedQuantiser(), StochasticAutomatonClassifier()).fit(X, y)
    >>> table = replay_log(model, X.iloc[:5].assign(time=0.1 * np.arange(5)))
    >>> list(table.columns)
    ['time', 'frame', 'p_0', 'p_1', 'p_2', 'state', 'confidence', 'log_likelihood',
     'impossible', 'uncertain', 'alarm']
    >>> bool(np.allclose(table.filter(regex="^p_"), model.predict_proba(X.iloc[:5])))
    True
    """
    if isinstance(min_confidence, (bool, np.bool_)) or not isinstance(min_confidence, Real) \
            or not 0 <= min_confidence <= 1:  # NaN too
        raise ValueError(f"min_confidence must be a number in [0, 1], got {min_confidence!r}")
    observer = _observer(model)
    names = _feature_names(observer)
    n_raw = observer._n_raw if observer._transformers is not None else \
        observer.automaton.n_features_in_
    options = dict(bag_options or {})
    for key, value in (("scan_topic", scan_topic), ("cloud_topic", cloud_topic),
                       ("odom_topic", odom_topic)):
        if value is not None:
            options[key] = value
    n, blocks, time, ids = _load_log(log, names, n_raw, perception=perception,
                                     time_column=time_column, sequence=sequence,
                                     bag_options=options)
    order, fresh = _replay_order(time, ids, "the table" if isinstance(log, pd.DataFrame)
                                 else "the recording" if isinstance(log, SensorRecording)
                                 else str(log))
    if not np.array_equal(order, np.arange(n)):
        blocks = iter([np.vstack(list(blocks))[order]])
    classes = observer.automaton.classes_
    proba = np.empty((n, len(classes)))
    loglik = np.empty(n)
    impossible = np.zeros(n, dtype=bool)
    from tqdm.auto import tqdm

    rows = [] if explain else None
    k = 0
    with tqdm(total=n, disable=not progress, unit="frame", file=sys.stderr,
              dynamic_ncols=True, leave=False) as bar:
        for block in blocks:
            for row in block:
                if k > 0 and fresh[k]:
                    observer.reset()
                try:
                    proba[k] = observer.update(row)
                except ValueError as exc:
                    raise ValueError(f"frame {order[k]}: {exc}") from None
                loglik[k] = observer.log_likelihood
                impossible[k] = observer.last_mode != RecoveryMode.NORMAL
                if rows is not None:
                    rows.append(np.asarray(observer.last_row, dtype=float))
                k += 1
                bar.update()
    confidence = proba.max(axis=1)
    uncertain = confidence < min_confidence
    table = pd.DataFrame({"time": time[order], "frame": order})
    for j, c in enumerate(classes):
        table[f"p_{c}"] = proba[:, j]
    table["state"] = classes[np.argmax(proba, axis=1)]
    table["confidence"] = confidence
    table["log_likelihood"] = loglik
    table["impossible"] = impossible.astype(np.int64)
    table["uncertain"] = uncertain.astype(np.int64)
    table["alarm"] = (impossible | uncertain).astype(np.int64)
    if rows is not None and n:
        # the signals as the log names them (the automaton may know them as x0, x1, ...)
        names = [observer._column_name(int(c)).strip("'")
                 for c in observer.automaton.output_columns_]
        _add_evidence(table, observer.automaton, np.vstack(rows), np.cumsum(fresh) - 1, names)
    table.attrs["classes"] = list(classes)
    table.attrs["min_confidence"] = float(min_confidence)
    return table


def _add_evidence(table, automaton, rows, sequence, signal_names):
    """The explanation's runner-up, margin and each term's share of it, as columns."""
    levels = rows.astype(np.int64) if np.all(rows == np.round(rows)) and \
        np.isfinite(rows).all() else rows
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the replay warned already, row by row
        explanation = automaton.explain(levels, sequence_ids=sequence, leave_out=False)
    classes = explanation.classes
    table["runner_up"] = classes[explanation.runner_up]
    table["margin"] = explanation.margin
    signals = list(explanation.signal_names)
    for t, name in enumerate(explanation.term_names):
        if name in signals:
            name = signal_names[signals.index(name)]
        table[f"evidence_{name}"] = explanation.contributions[:, t]


def plot_replay(table, *, ax=None):
    """The belief of a replay over time (:func:`plot_belief`), impossible frames marked.

    Parameters
    ----------
    table : pandas.DataFrame
        The output of :func:`replay_log`.
    ax : matplotlib Axes, default=None

    Returns
    -------
    ax : matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import pandas as pd
    >>> from skautomata.inference import plot_replay
    >>> table = pd.DataFrame({"time": [0.0, 0.1], "p_road": [0.9, 0.3],
    ...                       "p_trees": [0.1, 0.7], "impossible": [0, 1]})
    >>> plot_replay(table).get_xlabel()
    'time'
    """
    from ..plotting import BeliefDisplay

    columns = [c for c in table.columns if str(c).startswith("p_")]
    classes = table.attrs.get("classes", [str(c)[2:] for c in columns])
    display = BeliefDisplay.from_predictions(
        table[columns].to_numpy(dtype=float), classes, time=table["time"].to_numpy(),
        recovered=table["impossible"].to_numpy(dtype=bool),
        threshold=table.attrs.get("min_confidence", 0.5), ax=ax)
    return display.ax_


def replay_command(args):
    """The ``skautomata replay`` command: a model over a log, a problem told in one line.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``skautomata replay`` (see
        :func:`skautomata.cli.build_parser`).

    Returns
    -------
    status : int
        0 once the table (and the figure) is written, then the run's
        warnings on stderr (one line each); 2 on a problem with the model,
        the log or the output files: one line on stderr, the error alone,
        and no file created or changed.
    """
    try:
        return _replay(args)
    except _CommandError as exc:
        print(f"skautomata replay: error: {exc}", file=sys.stderr)
        return 2


class _CommandError(Exception):
    """A problem with the command line's files, told in one line without traceback."""


def _writable_file(option, path, force):
    """``path`` can be created: its folder exists, it is not a folder, nor a file unforced."""
    path = Path(path)
    if path.is_dir():
        raise _CommandError(f"{option} {str(path)!r} is a folder; give a file name")
    if not path.parent.is_dir():
        raise _CommandError(f"{option} {str(path)!r}: no folder {str(path.parent)!r}")
    if os.path.lexists(path) and not force:
        raise _CommandError(f"{option} {str(path)!r} exists; give --force to replace it")
    return path


def _same_or_inside(path, other):
    """Whether ``path`` is ``other`` or lies in the folder ``other``, links resolved."""
    path, other = Path(os.path.realpath(path)), Path(os.path.realpath(other))
    return path == other or other in path.parents or \
        (path.exists() and other.exists() and os.path.samefile(path, other))


def _check_outputs(args):
    """The output files: never an input, never each other, a plot format known."""
    force = getattr(args, "force", False)
    out = None if args.out is None else _writable_file("--out", args.out, force)
    plot = None if args.plot is None else _writable_file("--plot", args.plot, force)
    for option, path in (("--out", out), ("--plot", plot)):
        if path is None:
            continue
        for role, given in (("the model file", args.model), ("the log", args.log)):
            if _same_or_inside(path, given):
                raise _CommandError(f"{option} {str(path)!r} is {role} {str(given)!r} (or a "
                                    "link to it, or inside it); give another file name")
    if out is not None and plot is not None and _same_or_inside(out, plot):
        raise _CommandError(f"--out {str(out)!r} and --plot {str(plot)!r} are the same file; "
                            "give two file names")
    if plot is not None:
        from matplotlib.backend_bases import FigureCanvasBase

        formats = sorted(FigureCanvasBase.get_supported_filetypes())
        if plot.suffix[1:].lower() not in formats:
            raise _CommandError(f"--plot {str(plot)!r}: the suffix names the figure's format, "
                                f"one of {', '.join('.' + f for f in formats)}")
    return out, plot


def _check_numbers(args):
    """The numeric options: finite, and positive where a length."""
    for option, value, low, strict in (("--tolerance", args.tolerance, 0.0, False),
                                       ("--laser-height", args.laser_height, 0.0, True),
                                       ("--max-range", args.max_range, 0.0, True),
                                       ("--min-confidence", args.min_confidence, 0.0, False)):
        if value is None:
            continue
        if not np.isfinite(value) or value < low or (strict and value == low):
            what = "positive" if strict else "non-negative"
            raise _CommandError(f"{option} must be a finite {what} number, got {value}")
    if not args.min_confidence <= 1:
        raise _CommandError(f"--min-confidence must be in [0, 1], got {args.min_confidence}")


def _write_outputs(table, out, plot):
    """The table and the figure, each replaced whole or left as it was.

    Both are written in full before either is renamed over its file, so a
    failed write (a full disk, ...) leaves both files as they were.
    """
    with contextlib.ExitStack() as stack:
        if plot is not None:
            from matplotlib.figure import Figure

            fig = Figure(figsize=(10, 3.5), layout="constrained")
            plot_replay(table, ax=fig.add_subplot())
            handle = stack.enter_context(atomic_write(plot, "wb"))
            fig.savefig(handle, format=plot.suffix[1:].lower())
        if out is None:
            table.to_csv(sys.stdout, index=False)
        else:
            # entered last, renamed first: the table, then the figure
            handle = stack.enter_context(atomic_write(out, "w", newline=""))
            table.to_csv(handle, index=False)


def _replay(args):
    """The ``replay`` command; returns 0 or raises _CommandError."""
    out, plot = _check_outputs(args)
    _check_numbers(args)
    bag_options = {"tolerance": args.tolerance, "laser_height": args.laser_height,
                   "unmatched": "drop" if args.drop_unmatched else "keep"}
    if args.max_range is not None:
        bag_options["max_range"] = args.max_range
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            table = replay_log(args.model, args.log, scan_topic=args.scan_topic,
                               cloud_topic=args.cloud_topic, odom_topic=args.odom_topic,
                               min_confidence=args.min_confidence, time_column=args.time,
                               sequence=args.sequence, bag_options=bag_options,
                               progress=not args.quiet and sys.stderr.isatty(),
                               explain=args.explain)
        except (ValueError, ImportError) as exc:
            # the error line alone: it names the problem (a failed run's warnings are not told)
            raise _CommandError(str(exc).splitlines()[0]) from None
        try:
            _write_outputs(table, out, plot)
        except OSError as exc:
            raise _CommandError(f"cannot write the output ({exc.strerror or exc}); nothing "
                                "was replaced") from None
    shown = set()
    for w in caught:  # the replay's and the figure's, once the outputs are written
        text = (str(w.message).strip().splitlines() or [w.category.__name__])[0]
        if text not in shown:
            shown.add(text)
            print(f"skautomata replay: warning: {text}", file=sys.stderr)
    if not args.quiet:
        print(f"skautomata replay: {len(table)} frames, {int(table['impossible'].sum())} "
              f"impossible, {int(table['uncertain'].sum())} uncertain"
              + (f" -> {out}" if out is not None else ""), file=sys.stderr)
    return 0
