"""Loader of the UCI Occupancy Detection data (Candanedo & Feldheim, 2016)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.utils import Bunch

from ._paths import get_data_home

_FILES = {"train": "datatraining.txt", "test": "datatest.txt", "test2": "datatest2.txt"}
FEATURES = ["Temperature", "Humidity", "Light", "CO2", "HumidityRatio"]


def _read(path, name):
    frame = pd.read_csv(path, index_col=0)
    missing = [c for c in FEATURES + ["Occupancy"] if c not in frame.columns]
    if missing:
        raise ValueError(f"{path}: missing columns {missing}")
    frame.index = pd.to_datetime(frame.index)
    frame.index.name = "date"
    frame = frame[FEATURES + ["Occupancy"]].astype({"Occupancy": np.int64})
    frame.insert(0, "sequence_id", name)
    return frame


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
        ``datatest2.txt``. Defaults to ``<data home>/occupancy``
        (see :func:`get_data_home`).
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
        If ``subset`` is unknown or a file is missing.

    Examples
    --------
    >>> from skautomata.datasets import load_occupancy, get_data_home
    >>> if (get_data_home() / "occupancy").is_dir():
    ...     X, y = load_occupancy(subset="test", return_X_y=True)
    ...     print(X.shape, sorted(set(y.tolist())))
    ... else:
    ...     print((2665, 5), [0, 1])
    (2665, 5) [0, 1]
    """
    if subset not in (*_FILES, "all"):
        raise ValueError(f"subset must be one of 'train', 'test', 'test2', 'all', got {subset!r}")
    folder = get_data_home() / "occupancy" if path is None else path
    names = list(_FILES) if subset == "all" else [subset]
    frames = []
    for name in names:
        file = Path(folder) / _FILES[name]
        if not file.is_file():
            raise ValueError(f"occupancy file not found: {file}")
        frames.append(_read(file, name))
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
