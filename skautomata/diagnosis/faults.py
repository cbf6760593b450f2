"""Simulated sensor faults, to test diagnosis: injected into copies, never in place.

Two levels:

* the **raw recording** (:class:`~skautomata.datasets.SensorRecording`):
  :func:`freeze_laser` (the scan repeats one frame) and :func:`blind_camera`
  (the stereo cloud empty or a few points); compute the signals afterwards
  with :class:`~skautomata.perception.PerceptionSignals`;
* the **signal table**: :func:`stick_signal` (one column constant from some
  row on), fast enough for tests on the built-in table.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state

from ._validation import check_int, n_samples


def _copy_recording(recording):
    copy = recording[np.arange(len(recording))]   # per-frame arrays copied, lists new
    copy.meta = dict(recording.meta)
    return copy


def _span(n, onset, stop):
    """``(onset, stop)`` as ints with ``0 <= onset < stop <= n``; floats are refused."""
    if n == 0:
        raise ValueError("the fault needs at least one frame, got an empty recording")
    try:
        onset = check_int("onset", onset, min_val=0, max_val=n - 1)
        stop = n if stop is None else check_int("stop", stop, min_val=onset + 1, max_val=n)
    except ValueError as exc:
        raise ValueError(f"the fault must cover frames inside 0..{n - 1}: {exc}") from None
    return onset, stop


def _note(copy, fault, onset, stop, **details):
    copy.meta["faults"] = list(copy.meta.get("faults", [])) + [
        dict(fault=fault, onset=onset, stop=stop, **details)]
    return copy


def freeze_laser(recording, onset, stop=None):
    """A frozen laser: from frame ``onset`` (to ``stop``) every scan repeats frame ``onset``'s.

    Parameters
    ----------
    recording : SensorRecording
    onset : int
        First frozen frame, an integer in ``[0, n_frames - 1]``.
    stop : int, default=None
        First healthy frame again, an integer in ``(onset, n_frames]``;
        ``None``: to the end.

    Returns
    -------
    faulty : SensorRecording
        A copy; ``meta["faults"]`` lists what was injected.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.diagnosis import freeze_laser
    >>> rec = SensorRecording(time=np.arange(4.0), scans=np.arange(12.0).reshape(4, 3),
    ...                       scan_angles=np.array([-1.0, 0.0, 1.0]), max_range=20.0,
    ...                       clouds=[np.zeros((0, 3))] * 4)
    >>> freeze_laser(rec, 1).scans[:, 0].tolist(), rec.scans[:, 0].tolist()
    ([0.0, 3.0, 3.0, 3.0], [0.0, 3.0, 6.0, 9.0])
    """
    onset, stop = _span(len(recording), onset, stop)
    copy = _copy_recording(recording)
    copy.scans = np.array(copy.scans, dtype=float)
    copy.scans[onset:stop] = copy.scans[onset]
    if copy.scan_labels is not None:
        copy.scan_labels = np.array(copy.scan_labels)
        copy.scan_labels[onset:stop] = copy.scan_labels[onset]
    return _note(copy, "frozen laser", onset, stop)


def blind_camera(recording, onset, stop=None, *, n_points=0, random_state=None):
    """A blinded stereo camera: from frame ``onset`` each cloud keeps at most ``n_points`` points.

    Parameters
    ----------
    recording : SensorRecording
    onset : int
        First blinded frame, an integer in ``[0, n_frames - 1]``.
    stop : int, default=None
        First healthy frame again, an integer in ``(onset, n_frames]``;
        ``None``: to the end.
    n_points : int >= 0, default=0
        Points kept per frame (drawn at random); 0: empty clouds.
    random_state : int, RandomState instance or None, default=None

    Returns
    -------
    faulty : SensorRecording
        A copy; ``meta["faults"]`` lists what was injected.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.datasets import SensorRecording
    >>> from skautomata.diagnosis import blind_camera
    >>> rec = SensorRecording(time=np.arange(3.0), scans=np.full((3, 3), 5.0),
    ...                       scan_angles=np.array([-1.0, 0.0, 1.0]), max_range=8.0,
    ...                       clouds=[np.ones((50, 3))] * 3)
    >>> [len(c) for c in blind_camera(rec, 1, n_points=4, random_state=0).clouds]
    [50, 4, 4]
    """
    onset, stop = _span(len(recording), onset, stop)
    n_points = check_int("n_points", n_points, min_val=0)
    rng = check_random_state(random_state)
    copy = _copy_recording(recording)
    labels = copy.cloud_labels
    for i in range(onset, stop):
        cloud = np.asarray(copy.clouds[i])
        keep = np.sort(rng.permutation(len(cloud))[:n_points])
        copy.clouds[i] = cloud[keep]
        if labels is not None:
            labels[i] = np.asarray(labels[i])[keep]
    return _note(copy, "blinded camera", onset, stop, n_points=n_points)


def stick_signal(X, column, onset, stop=None, *, value=None):
    """One signal stuck at a value from row ``onset`` (to ``stop``); a copy of X.

    Parameters
    ----------
    X : DataFrame or ndarray of shape (n_samples, n_features)
        Rows in time order (one sequence, or positions counted over all rows).
    column : str or int
        Column name (DataFrame) or position (an integer).
    onset : int
        First stuck row (position), an integer in ``[0, n_samples - 1]``.
    stop : int, default=None
        First healthy row again, an integer in ``(onset, n_samples]``;
        ``None``: to the end.
    value : float, default=None
        The stuck value; ``None``: the value at row ``onset`` (the sensor
        freezes on its last reading).

    Returns
    -------
    faulty : same type as X

    Raises
    ------
    ValueError
        If the rows or the column are outside X.
    TypeError
        If ``onset``, ``stop`` or a position ``column`` is not an integer.

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import stick_signal
    >>> X = np.arange(8.0).reshape(4, 2)
    >>> stick_signal(X, 1, 2)[:, 1].tolist(), stick_signal(X, 0, 1, 3, value=-1)[:, 0].tolist()
    ([1.0, 3.0, 5.0, 5.0], [0.0, -1.0, -1.0, 6.0])
    """
    onset, stop = _span(n_samples(X), onset, stop)
    if hasattr(X, "iloc"):
        faulty = X.copy()
        if isinstance(column, (int, np.integer)):
            j = check_int("column", column, min_val=0, max_val=faulty.shape[1] - 1)
        elif column in faulty.columns:
            j = faulty.columns.get_loc(column)
        else:
            raise ValueError(f"column {column!r} is not a column of X "
                             f"({list(faulty.columns)[:10]})")
        stuck = faulty.iloc[onset, j] if value is None else value
        faulty.iloc[onset:stop, j] = stuck
        return faulty
    faulty = np.array(X, dtype=float, copy=True)
    if faulty.ndim != 2:
        raise ValueError(f"X must be 2-D (n_samples, n_features), got shape {faulty.shape}")
    j = check_int("column", column, min_val=0, max_val=faulty.shape[1] - 1)
    stuck = faulty[onset, j] if value is None else value
    faulty[onset:stop, j] = stuck
    return faulty
