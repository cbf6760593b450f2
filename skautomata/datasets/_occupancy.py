"""Loader of the UCI Occupancy Detection data (Candanedo & Feldheim, 2016)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.utils import Bunch

from ._fetch import read_registered

_FILES = {"train": "datatraining.txt", "test": "datatest.txt", "test2": "datatest2.txt"}
FEATURES = ["Temperature", "Humidity", "Light", "CO2", "HumidityRatio"]


def _read(path, name, raw=None):
    """One occupancy file (or its content ``raw``) as a checked, time-indexed frame.

    Every problem is a ``ValueError`` naming the file and, for a bad row,
    its line (the header is line 1).
    """
    try:
        frame = pd.read_csv(path if raw is None else io.BytesIO(raw), index_col=0,
                            skip_blank_lines=False)
    except pd.errors.EmptyDataError:
        raise ValueError(f"{path}: empty file; expected a header line and data rows") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ValueError(f"{path}: not a readable CSV table: {first}") from None
    missing = [c for c in FEATURES + ["Occupancy"] if c not in frame.columns]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}")
    lines = np.arange(len(frame)) + 2
    blank = frame.isna().all(axis=1).to_numpy() & frame.index.isna()
    frame, lines = frame[~blank], lines[~blank]
    if len(frame) == 0:
        raise ValueError(f"{path}: no data rows after the header")
    frame.index = _timestamps(frame.index, path, lines)
    frame.index.name = "date"
    features = _numeric(frame[FEATURES], path, lines)
    target = _occupancy(frame["Occupancy"], path, lines)
    frame = features.assign(Occupancy=target)
    frame.insert(0, "sequence_id", name)
    return frame


def _timestamps(index, path, lines):
    """Parsed dates, in time order (equal stamps allowed)."""
    stamps = pd.to_datetime(pd.Series(index), errors="coerce")
    bad = np.flatnonzero(stamps.isna().to_numpy())
    if bad.size:
        k = bad[0]
        raise ValueError(f"{path}, line {lines[k]}: cannot read the date {str(index[k])!r}")
    stamps = pd.DatetimeIndex(stamps)
    back = np.flatnonzero(np.diff(stamps.asi8) < 0)
    if back.size:
        k = back[0] + 1
        raise ValueError(f"{path}, line {lines[k]}: the date {stamps[k]} is earlier than the "
                         f"one before it ({stamps[k - 1]}); rows must be in time order")
    return stamps


def _numeric(features, path, lines):
    """The sensor columns as floats; missing readings stay NaN, text is an error."""
    out = features.apply(pd.to_numeric, errors="coerce")
    bad = out.isna().to_numpy() & features.notna().to_numpy()
    if bad.any():
        k, j = np.argwhere(bad)[0]
        raise ValueError(f"{path}, line {lines[k]}: {FEATURES[j]} is not a number "
                         f"({str(features.iloc[k, j])!r})")
    return out.astype(float)


def _occupancy(target, path, lines):
    """The target as int64 0/1; missing, fractional or other values are errors."""
    values = pd.to_numeric(target, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isin(values, [0.0, 1.0]))
    if bad.size:
        k = bad[0]
        shown = "missing" if pd.isna(target.iloc[k]) else str(target.iloc[k])
        raise ValueError(f"{path}, line {lines[k]}: Occupancy must be 0 or 1, got {shown}")
    return values.astype(np.int64)


def load_occupancy(path=None, *, subset="train", return_X_y=False, as_frame=False):
    """The UCI Occupancy Detection data: one row a minute, room occupied or not.

    Five sensor readings (temperature, humidity, light, CO2, humidity ratio)
    of an office, with the room's occupancy (0/1) as target. The three files
    are separate recordings; each is time ordered with long runs of the same
    label, a natural test for sequence models.

    Parameters
    ----------
    path : str or Path, optional
        Folder holding ``datatraining.txt``, ``datatest.txt`` and
        ``datatest2.txt``. Default: the copies shipped with the package
        (checked against their SHA-256), so no download and no data folder
        is needed; only when a copy is missing, ``<data home>/occupancy``
        (see :func:`get_data_home`) and then a download (see
        :func:`fetch_file`).
    subset : {"train", "test", "test2", "all"}, default="train"
        Which file; ``"all"`` concatenates the three (train, test, test2).
    return_X_y : bool, default=False
        Return ``(data, target)`` instead of a Bunch.
    as_frame : bool, default=False
        Give ``data`` as a DataFrame and ``target`` as a Series.

    Returns
    -------
    data : Bunch
        ``data`` (n, 5), ``target`` (n,), ``feature_names``, ``target_names``,
        ``frame`` (DataFrame with the features, ``Occupancy`` and
        ``sequence_id``, indexed by time; None unless ``as_frame``),
        ``sequence_ids`` (file name of each row: "train", "test", "test2"),
        ``time`` (seconds since the start of each row's recording), ``timestamps``
        and ``DESCR``.
    (data, target) : tuple if ``return_X_y``

    Raises
    ------
    ValueError
        If ``subset`` is unknown, a packaged copy is damaged, a file given
        by ``path`` is missing, empty or has no data rows; and, naming the
        file and line, for a date that cannot be read, a date earlier than
        the row before (rows must be in time order), a sensor value that is
        not a number, or an Occupancy that is missing or not 0 or 1. Empty
        sensor fields are missing readings (NaN).

    Notes
    -----
    Candanedo, L. M. and Feldheim, V. (2016), "Accurate occupancy detection
    of an office room from light, temperature, humidity and CO2
    measurements using statistical learning models", Energy and Buildings
    112, 28-39. Data from the UCI Machine Learning Repository,
    https://archive.ics.uci.edu/dataset/357/occupancy+detection, licensed
    under CC BY 4.0; the packaged copies are the original files without
    their row-number column, values unchanged (see
    ``datasets/data/ATTRIBUTION.md``).

    Examples
    --------
    >>> from skautomata.datasets import load_occupancy
    >>> X, y = load_occupancy(subset="test", return_X_y=True)
    >>> X.shape, sorted(set(y.tolist()))
    ((2665, 5), [0, 1])
    """
    if subset not in (*_FILES, "all"):
        raise ValueError(f"subset must be one of 'train', 'test', 'test2', 'all', got {subset!r}")
    names = list(_FILES) if subset == "all" else [subset]
    frames = []
    for name in names:
        if path is None:  # the packaged copy, else the data home
            file, raw = read_registered(f"occupancy/{_FILES[name]}")
        else:
            file, raw = Path(path) / _FILES[name], None
            if not file.is_file():
                raise ValueError(f"occupancy file not found: {file}")
        frames.append(_read(file, name, raw))
    frame = pd.concat(frames)
    X = frame[FEATURES].to_numpy(dtype=float)
    y = frame["Occupancy"].to_numpy()
    seq = frame["sequence_id"].to_numpy()
    stamps = frame.index.to_numpy()
    time = np.empty(len(frame))
    for name in names:
        m = seq == name
        time[m] = (stamps[m] - stamps[m][0]) / np.timedelta64(1, "s")
    if as_frame:
        data, target = frame[FEATURES], frame["Occupancy"]
    else:
        data, target = X, y
    if return_X_y:
        return data, target
    return Bunch(data=data, target=target, feature_names=list(FEATURES),
                 target_names=np.array(["empty", "occupied"]),
                 frame=frame if as_frame else None, sequence_ids=seq, time=time,
                 timestamps=stamps, DESCR=load_occupancy.__doc__)
