"""The ``skautomata`` console script: ``skautomata benchmark`` and ``skautomata replay``.

This module is the command line only: its options, and which command runs.
The main job of ``benchmark`` is :func:`skautomata.benchmark.benchmark_command`;
``replay`` is :func:`skautomata.inference.replay_command`. ``python -m
skautomata`` runs it too.

Examples
--------
Run the paper's comparison on the built-in orchard signal table and the shared real
sequences (wall-following, occupancy), each in its own folder of the report::

    skautomata benchmark --out report

On your own table (one row per time step, rows in time order per sequence)::

    skautomata benchmark --data log.csv --target zone --sequence tour --input motion

A saved model over a recorded log, frame by frame as on the robot::

    skautomata replay model.npz tour.bag --odom-topic /odom --out belief.csv
"""

from __future__ import annotations

import argparse

from . import __version__
from .benchmark import CHECKPOINT_NAME, DEFAULT_METHODS, benchmark_command
from .inference import replay_command

#: The handler of each command: the parsed arguments in, the exit status out.
_COMMANDS = {"benchmark": benchmark_command, "replay": replay_command}


def _split_list(text):
    return [c.strip() for c in text.split(",") if c.strip()] if text else []


def _int_list(text):
    try:
        vals = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}")
    if not vals or min(vals) < 1:
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return vals


def _names(text):
    """A non-empty comma-separated list of names (``--methods``, ``--columns``)."""
    names = _split_list(text)
    if not names:
        raise argparse.ArgumentTypeError(f"expected one name or more, got {text!r}")
    return names


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser():
    """The argument parser of the ``skautomata`` console script.

    Returns
    -------
    parser : argparse.ArgumentParser

    Examples
    --------
    >>> from skautomata.cli import build_parser
    >>> args = build_parser().parse_args(["benchmark", "--quick", "--methods", "svm_rbf,ghmm"])
    >>> args.quick, args.methods
    (True, ['svm_rbf', 'ghmm'])
    """
    parser = _OneLineParser(prog="skautomata", description=(
        "Stochastic-automaton classification with optimised signal quantisation."))
    parser.add_argument("--version", action="version", version=f"skautomata {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    b = sub.add_parser("benchmark", help="compare the automaton with SVMs, AdaBoost, GHMM, ...",
                       description=(
                           "Compare methods under the paper's 5x2 random-sampling CV and a "
                           "sequence-aware 5x2 CV; write a report folder (summary.md, PNG "
                           "figures, results.csv/json). Default data: the built-in orchard "
                           "signal table, then the real sequences of the data home "
                           "(wall-following, occupancy) under the sequence-aware protocol, "
                           "each in its own sub-folder; --data FILE.csv: only that table."))
    d = b.add_argument_group("data")
    d.add_argument("--data", metavar="FILE.csv",
                   help="your table, then the only one compared (default: built-in orchard "
                        "table and the real sequences)")
    d.add_argument("--no-real-data", action="store_true",
                   help="only the orchard table: leave out the wall-following and occupancy "
                        "sequences")
    d.add_argument("--target", metavar="COL", help="column of state labels")
    d.add_argument("--sequence", metavar="COL",
                   help="column of sequence ids (default: one sequence in row order)")
    d.add_argument("--input", metavar="COL",
                   help="discrete input column (e.g. motion), never quantised")
    d.add_argument("--still", metavar="VALUE",
                   help="input value meaning 'standing still' (default: the smallest)")
    d.add_argument("--columns", type=_names, metavar="C1,C2",
                   help="signal columns (default: all others)")
    d.add_argument("--drop", type=_split_list, default=[], metavar="C1,C2",
                   help="columns to ignore (e.g. a timestamp)")
    r = b.add_argument_group("run")
    r.add_argument("--protocol", choices=("paper", "sequence", "both"), default="both",
                   help="paper: 5 x stratified random 2-fold CV as in the paper (optimistic: "
                        "neighbouring frames on both sides); sequence: 5 x 2-fold over whole "
                        "sequences (contiguous blocks when fewer than 6); both (default: "
                        "%(default)s). The real sequences always use the sequence protocol")
    r.add_argument("--methods", type=_names, metavar="M1,M2",
                   help=f"built-ins: {', '.join(DEFAULT_METHODS)}; or a class path such as "
                        "sklearn.ensemble.RandomForestClassifier, whose module is imported "
                        "(name only modules you trust; default: all built-ins)")
    r.add_argument("--repeats", type=int, default=5, help="repetitions of 2-fold CV (5)")
    r.add_argument("--features", type=_int_list, default=[5, 10, 15], metavar="5,10,15",
                   help="feature counts of the scaling study (signals replicated)")
    r.add_argument("--sizes", type=_int_list, metavar="N1,N2",
                   help="sample counts of the scaling study (default 1000,3000,10000,30000; "
                        "full: up to 100000; quick: 200,400,800)")
    r.add_argument("--time-budget", type=float, metavar="S",
                   help="seconds allowed for one scaling measurement (default 10; full: 60; "
                        "quick: 5): a measurement predicted from the smaller ones to take "
                        "longer is skipped, not started")
    r.add_argument("--scaling-budget", type=float, metavar="S",
                   help="seconds allowed for the whole scaling study (default 30; full: no "
                        "limit; quick: 30)")
    r.add_argument("--no-scaling", action="store_true", help="skip the scaling study")
    r.add_argument("--quick", action="store_true",
                   help="at most 500 rows per table, small grids, small scaling study")
    r.add_argument("--max-rows", type=int, metavar="N",
                   help="keep every k-th row so that at most N rows remain per table "
                        "(default: orchard 2281, the paper's frame count; wall-following "
                        "2728; occupancy 3500; your --data table: all; quick: 500; full: all)")
    r.add_argument("--full", action="store_true",
                   help="the exhaustive run: every row of every table, exhaustive SVM grid "
                        "searches on 3 inner folds, over-time methods re-tuning their SVM in "
                        "each of their 3 inner folds, every method on the real sequences, "
                        "scaling sizes up to 100000 at 60 s per measurement (hours on 2 "
                        "cores)")
    r.add_argument("--window-features", action="store_true",
                   help="also run every frame classifier and over-time method fed the same "
                        "causal window features of its columns (<method>_windows: the mean, "
                        "standard deviation and change over the last 5 and 15 rows of each "
                        "sequence, computed inside each fold), so the report separates what "
                        "the features add from what the automaton adds")
    r.add_argument("--seed", type=int, default=0, help="seed of splits and estimators")
    r.add_argument("--n-jobs", type=int, default=-1,
                   help="joblib workers of the cross-validation (default: %(default)s, all "
                        "CPUs; results are the same for every value)")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler, e.g. tcp://host:8786 (needs skautomata[distributed])")
    r.add_argument("--out", default="benchmark-report", metavar="DIR",
                   help="report folder (default: %(default)s), checked before any work; the "
                        "files of an earlier report there are removed first; finished tasks "
                        f"are kept in {CHECKPOINT_NAME} folders as they come, so that a rerun "
                        "with the same settings resumes an interrupted run")
    r.add_argument("--quiet", action="store_true",
                   help="no progress bar or lines (warnings and the final table still shown)")
    _add_replay_parser(sub)
    return parser


def _add_replay_parser(sub):
    p = sub.add_parser(
        "replay", help="run a saved model over a recorded log (ROS bag or CSV of signals)",
        description=(
            "Run a model file (skautomata.inference.save_model) over a recorded log one frame "
            "at a time, as the robot would: a ROS bag (.bag, a ROS 2 bag folder, .db3, .mcap; "
            "needs skautomata[ros]) through the perception to the signals, or a CSV table of "
            "signals with the model's column names. Writes per frame the time, the belief "
            "p_<state> of each state, the state, its confidence, log_likelihood and the "
            "alarms: impossible (no state could produce the observation: the observer "
            "recovered), uncertain (confidence below --min-confidence) and alarm (either). "
            "The log is replayed sequence after sequence, each in time order: a time going "
            "back within a sequence is refused (give --sequence for a log of several tours). "
            "An output file is never an input, and an existing one is replaced only with "
            "--force, whole or not at all."))
    p.add_argument("model", metavar="MODEL", help="model file (.npz) from save_model")
    p.add_argument("log", metavar="LOG", help="ROS bag or CSV table of signals")
    p.add_argument("--out", metavar="FILE.csv", help="the per-frame table (default: stdout)")
    p.add_argument("--plot", metavar="FILE.png",
                   help="also draw the belief over time (the suffix names the format: .png, "
                        ".pdf, .svg, ...)")
    p.add_argument("--force", action="store_true",
                   help="replace an existing --out or --plot file (never the model or the log)")
    p.add_argument("--scan-topic", metavar="TOPIC",
                   help="sensor_msgs/LaserScan topic (default: the bag's only one)")
    p.add_argument("--cloud-topic", metavar="TOPIC", help="sensor_msgs/PointCloud2 topic")
    p.add_argument("--odom-topic", metavar="TOPIC",
                   help="nav_msgs/Odometry topic (needed for a model taking 'moving')")
    p.add_argument("--tolerance", type=float, default=0.1, metavar="S",
                   help="a frame takes the latest cloud and odometry message at most S "
                        "seconds older than its scan (default: %(default)s)")
    p.add_argument("--drop-unmatched", action="store_true",
                   help="leave out the frames without a cloud or odometry message within "
                        "the tolerance")
    p.add_argument("--max-range", type=float, metavar="M",
                   help="laser readings at or beyond M are no return (default: range_max)")
    p.add_argument("--laser-height", type=float, default=0.5, metavar="M",
                   help="height of the laser above the ground (default: %(default)s)")
    p.add_argument("--min-confidence", type=float, default=0.5, metavar="P",
                   help="a frame whose state has less probability is uncertain "
                        "(default: %(default)s)")
    p.add_argument("--time", metavar="COL", help="CSV: the time column (default: 'time' if "
                                                 "present, else the row number)")
    p.add_argument("--sequence", metavar="COL",
                   help="CSV: column of sequence ids; the rows sharing an id are one sequence "
                        "(its rows in time order), the observer starts afresh at each")
    p.add_argument("--explain", action="store_true",
                   help="add the evidence per frame: runner_up, margin (nats) and one "
                        "evidence_<term> column per term (transitions, each signal), the "
                        "nats it gives the state over the runner-up")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary line")


def main(argv=None):
    """Entry point of the ``skautomata`` console script.

    Parameters
    ----------
    argv : list of str, default=None
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 on success, 2 on a usage or data error (one line on stderr).

    Examples
    --------
    >>> from skautomata.cli import main
    >>> main(["benchmark", "--data", "no-such-file.csv", "--target", "zone", "--quiet"])
    2
    """
    args = build_parser().parse_args(argv)
    return _COMMANDS[args.command](args)


__all__ = ["build_parser", "main"]
