"""Loader of the built-in table of perception signals of simulated tours."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pandas as pd
from sklearn.utils import Bunch

from ._world import ZONE_NAMES

#: The five perception signals of the built-in table (paper, Sec. 2.3), in column order.
ORCHARD_SIGNALS = ("y_gp", "y_o", "y_ls", "y_fs", "y_vp")
FEATURE_NAMES = list(ORCHARD_SIGNALS)
_FILE = "orchard_signals.csv.gz"

DESCR = """Perception signals of simulated orchard tours
--------------------------------------------

The five signals of Caponetti, Blas & Blanke, Sec. 2.3, computed by
``skautomata.perception.PerceptionSignals`` from raw laser scans and stereo
point clouds of ``simulate_orchard_tour``, one row per synchronised frame.

Tours (``tour_id``): 0 the paper-sized default tour (random_state=0, summer,
2,281 frames); 1 summer, 2 spring, 3 autumn, 4 winter (random_state = tour id);
5 summer with 12 people and a degraded stereo camera.

Columns
    y_gp   visible ground cells (0.25 m grid on the RANSAC plane); NaN: no plane
    y_o    occupied 0.25 m obstacle voxels above the plane
    y_ls   cells on the strongest line of the collapsed obstacle grid
    y_fs   laser free space, m^2 (Heron triangles of adjacent beams)
    y_vp   share of laser returns classified permeable; NaN: no returns
    moving discrete input, 1 moving / 0 standing still
    zone   true state: 1 open field, 2 headland, 3 dense trees, 4 sparse trees
    tour_id, season, frame, time (s), speed (m/s)

Regenerate with ``python benchmarks/make_signal_table.py``.
"""


def load_orchard_signals(*, return_X_y=False, as_frame=False):
    """Load the built-in table of perception signals of simulated tours.

    Six simulated tours (13,686 frames): the paper-sized default tour plus
    other seeds and seasons, so that cross-validation can split by whole tour.
    No simulation is needed.

    Parameters
    ----------
    return_X_y : bool, default=False
        Return ``(data, target)`` instead of a Bunch.
    as_frame : bool, default=False
        ``data`` as a DataFrame and ``target`` as a Series; the Bunch then also
        has ``frame``, the whole table.

    Returns
    -------
    data : Bunch
        ``data`` (n_frames, 5) signals ``y_gp, y_o, y_ls, y_fs, y_vp`` with NaN
        for undefined values; ``target`` the true zone (1..4); ``moving`` the
        motion input; ``sequence_id`` the tour of each frame (use as
        ``groups`` for cross-validation and as ``sequence_ids`` for sequence
        models); ``feature_names``, ``target_names`` (zone names by code
        1..4), ``frame`` (DataFrame or None) and ``DESCR``.
    (data, target) : tuple if ``return_X_y`` is True

    Examples
    --------
    >>> from skautomata.datasets import load_orchard_signals
    >>> bunch = load_orchard_signals()
    >>> bunch.data.shape, bunch.feature_names
    ((13686, 5), ['y_gp', 'y_o', 'y_ls', 'y_fs', 'y_vp'])
    >>> sorted(set(bunch.sequence_id.tolist()))
    [0, 1, 2, 3, 4, 5]
    >>> X, y = load_orchard_signals(return_X_y=True, as_frame=True)
    >>> X.columns.tolist(), y.name
    (['y_gp', 'y_o', 'y_ls', 'y_fs', 'y_vp'], 'zone')
    """
    with resources.files("skautomata.datasets").joinpath("data", _FILE).open("rb") as fh:
        table = pd.read_csv(fh, compression="gzip")
    data, target = table[FEATURE_NAMES], table["zone"]
    if not as_frame:
        data, target = data.to_numpy(dtype=float), target.to_numpy()
    if return_X_y:
        return data, target
    return Bunch(data=data, target=target,
                 moving=table["moving"].to_numpy(),
                 sequence_id=table["tour_id"].to_numpy(),
                 feature_names=list(FEATURE_NAMES),
                 target_names=np.array([ZONE_NAMES[z] for z in sorted(ZONE_NAMES)]),
                 frame=table if as_frame else None, DESCR=DESCR)
