"""Loader of the UCI Wall-Following Robot Navigation data (Freire et al., 2009)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.utils import Bunch

from ._fetch import read_registered

_FILE = "sensor_readings_24.data"
_SUBFOLDER = "wall_following"
FEATURES = [f"S{k}" for k in range(1, 25)]
TARGET = "OUTPUT"


def _is_header(fields):
    try:
        float(fields[0])
    except (ValueError, IndexError):
        return True
    return False


def _read(file, raw=None):
    """Ranges and actions of ``file`` (or of its content ``raw``), checked line by line."""
    n_cols = len(FEATURES) + 1
    rows, actions = [], []
    if raw is None:
        stream = open(file, newline="", encoding="utf-8", errors="replace")
    else:
        stream = io.StringIO(raw.decode("utf-8", errors="replace"), newline="")
    with stream as fh:
        for lineno, fields in enumerate(csv.reader(fh), start=1):
            if not fields or all(not f.strip() for f in fields):
                continue  # blank line
            fields = [f.strip() for f in fields]
            if not rows and lineno == 1 and _is_header(fields):
                if fields != FEATURES + [TARGET]:
                    raise ValueError(
                        f"{file}, line 1: expected the header {','.join(FEATURES)},{TARGET}, "
                        f"got {','.join(fields)[:120]!r}")
                continue
            if len(fields) != n_cols:
                raise ValueError(f"{file}, line {lineno}: expected {n_cols} columns "
                                 f"(24 ranges and the action), got {len(fields)}")
            try:
                values = [float(f) for f in fields[:-1]]
            except ValueError:
                bad = next(k for k, f in enumerate(fields[:-1]) if not _is_float(f))
                raise ValueError(f"{file}, line {lineno}: range {FEATURES[bad]} is not a "
                                 f"number: {fields[bad]!r}") from None
            if not fields[-1]:
                raise ValueError(f"{file}, line {lineno}: empty action ({TARGET})")
            rows.append(values)
            actions.append(fields[-1])
    if not rows:
        raise ValueError(f"{file}, line 1: no data rows (the file is empty or holds only "
                         "a header)")
    return np.asarray(rows, dtype=float), np.asarray(actions, dtype=object)


def _is_float(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def load_wall_following(path=None, *, as_frame=False):
    """The UCI Wall-Following Robot Navigation data: 24 ultrasonic ranges and the action.

    A SCITOS G5 robot drives clockwise along the walls of a room; a ring of
    24 ultrasonic sensors (``S1`` .. ``S24``, in metres, sampled at 9 Hz)
    gives the ranges and the target is the action the navigation rule took:
    ``Move-Forward``, ``Sharp-Right-Turn``, ``Slight-Left-Turn`` or
    ``Slight-Right-Turn``. The rows are one long recording in time order
    (5,456 rows, 395 changes of action): cut it into contiguous blocks for
    sequence-aware cross-validation (see
    :func:`skautomata.benchmark.blocked_splits`).

    Parameters
    ----------
    path : str or Path, optional
        The file ``sensor_readings_24.data`` or the folder holding it
        (a CSV with the header ``S1,...,S24,OUTPUT``; a file without the
        header is read as well). Default: the copy shipped with the package
        (checked against its SHA-256), so no download and no data folder is
        needed; only when that copy is missing,
        ``<data home>/wall_following`` (see :func:`get_data_home`) and then
        a download (see :func:`fetch_file`).
    as_frame : bool, default=False
        Give ``data`` as a DataFrame and ``target`` as a Series, and fill
        ``frame``.

    Returns
    -------
    data : Bunch
        ``data`` (n, 24) float ranges in file (time) order, ``target`` (n,)
        the action strings as written in the file, ``feature_names``
        (``S1`` .. ``S24``), ``target_names`` (sorted actions), ``frame``
        (DataFrame with the ranges and ``OUTPUT``; None unless
        ``as_frame``) and ``DESCR``.

    Raises
    ------
    ValueError
        If the file is missing, has no data rows, or a line has the wrong
        number of columns, a range that is not a number or an empty action
        (the message names the file and the line); if the packaged copy is
        damaged.

    Notes
    -----
    Freire, A. L., Barreto, G. A., Veloso, M. and Varela, A. T. (2009),
    "Short-term memory mechanisms in neural network learning of robot
    navigation tasks: a case study", Latin American Robotics Symposium.
    Data from the UCI Machine Learning Repository,
    https://archive.ics.uci.edu/dataset/194/wall+following+robot+navigation+data,
    licensed under CC BY 4.0; the packaged copy is the original file with
    a header row added, values unchanged (see ``datasets/data/ATTRIBUTION.md``).

    Examples
    --------
    >>> from skautomata.datasets import load_wall_following
    >>> b = load_wall_following()
    >>> b.data.shape, b.target_names.tolist()
    ((5456, 24), ['Move-Forward', 'Sharp-Right-Turn', 'Slight-Left-Turn', 'Slight-Right-Turn'])
    """
    if path is None:  # the packaged copy, else the data home
        file, raw = read_registered(f"{_SUBFOLDER}/{_FILE}")
    else:
        p = Path(path)
        file, raw = (p / _FILE if p.is_dir() else p), None
        if not file.is_file():
            raise ValueError(f"wall-following file not found: {file}")
    X, y = _read(file, raw)
    frame = None
    if as_frame:
        frame = pd.DataFrame(X, columns=FEATURES)
        frame[TARGET] = pd.Series(y, dtype=object)
        data, target = frame[FEATURES], frame[TARGET]
    else:
        data, target = X, y
    return Bunch(data=data, target=target, feature_names=list(FEATURES),
                 target_names=np.unique(y), frame=frame, DESCR=load_wall_following.__doc__)
