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


def _copy_recording(recording):
    copy = recording[np.arange(len(recording))]   # per-frame arrays copied, lists new
    copy.meta = dict(recording.meta)
    return copy


def _span(n, onset, stop):
    onset = int(onset)
    stop = n if stop is None else int(stop)
    if not 0 <= onset < n or not onset < stop <= n:
        raise ValueError(f"the fault must cover frames inside 0..{n - 1}: got onset={onset}, "
                         f"stop={stop}")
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
        First frozen frame.
    stop : int, default=None
        First healthy frame again; ``None``: to the end.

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
    stop : int, default=None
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
    if int(n_points) < 0:
        raise ValueError(f"n_points must be >= 0, got {n_points}")
    rng = check_random_state(random_state)
    copy = _copy_recording(recording)
    labels = copy.cloud_labels
    for i in range(onset, stop):
        cloud = np.asarray(copy.clouds[i])
        keep = np.sort(rng.permutation(len(cloud))[:int(n_points)])
        copy.clouds[i] = cloud[keep]
        if labels is not None:
            labels[i] = np.asarray(labels[i])[keep]
    return _note(copy, "blinded camera", onset, stop, n_points=int(n_points))


def stick_signal(X, column, onset, stop=None, *, value=None):
    """One signal stuck at a value from row ``onset`` (to ``stop``); a copy of X.

    Parameters
    ----------
    X : DataFrame or ndarray of shape (n_samples, n_features)
        Rows in time order (one sequence, or positions counted over all rows).
    column : str or int
        Column name (DataFrame) or position.
    onset : int
        First stuck row (position).
    stop : int, default=None
    value : float, default=None
        The stuck value; ``None``: the value at row ``onset`` (the sensor
        freezes on its last reading).

    Returns
    -------
    faulty : same type as X

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata.diagnosis import stick_signal
    >>> X = np.arange(8.0).reshape(4, 2)
    >>> stick_signal(X, 1, 2)[:, 1].tolist(), stick_signal(X, 0, 1, 3, value=-1)[:, 0].tolist()
    ([1.0, 3.0, 5.0, 5.0], [0.0, -1.0, -1.0, 6.0])
    """
    onset, stop = _span(len(X), onset, stop)
    if hasattr(X, "iloc"):
        faulty = X.copy()
        j = faulty.columns.get_loc(column) if not isinstance(column, (int, np.integer)) \
            else int(column)
        stuck = faulty.iloc[onset, j] if value is None else value
        faulty.iloc[onset:stop, j] = stuck
        return faulty
    faulty = np.array(X, dtype=float, copy=True)
    stuck = faulty[onset, int(column)] if value is None else value
    faulty[onset:stop, int(column)] = stuck
    return faulty
