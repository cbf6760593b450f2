"""The built-in signal table: the five signals of a few simulated tours.

:func:`make_signal_table` simulates the tours of :data:`TABLE_TOURS` with
:func:`~skautomata.datasets.simulate_orchard_tour` and runs
:class:`PerceptionSignals` on them; the result ships as
``skautomata/datasets/data/orchard_signals.csv.gz`` and is read back by
:func:`~skautomata.datasets.load_orchard_signals`. Regenerate it with
``python benchmarks/make_signal_table.py``.

Layering: above every transformer -- it imports :mod:`._signals` and
:mod:`._base`, and only the package imports it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .._files import atomic_write
from ._base import SIGNAL_NAMES
from ._signals import PerceptionSignals

#: The tours of the table: the paper-sized default tour (tour 0) and other
#: seeds, seasons and conditions, so that cross-validation can split by tour.
TABLE_TOURS = (
    {"tour_id": 0, "random_state": 0, "season": "summer"},
    {"tour_id": 1, "random_state": 1, "season": "summer"},
    {"tour_id": 2, "random_state": 2, "season": "spring"},
    {"tour_id": 3, "random_state": 3, "season": "autumn"},
    {"tour_id": 4, "random_state": 4, "season": "winter"},
    {"tour_id": 5, "random_state": 5, "season": "summer", "n_people": 12,
     "stereo_degradation": 0.3},
)

#: Columns of the table, in order.
TABLE_COLUMNS = ("tour_id", "season", "frame", "time", "speed", "moving", "zone",
                 *SIGNAL_NAMES)

TABLE_PATH = Path(__file__).resolve().parent.parent / "datasets" / "data" / \
    "orchard_signals.csv.gz"


def simulate_table_tour(spec, **overrides):
    """Simulate the tour described by one entry of :data:`TABLE_TOURS`."""
    from ..datasets import simulate_orchard_tour
    kwargs = {k: v for k, v in spec.items() if k != "tour_id"}
    kwargs.update(overrides)
    return simulate_orchard_tour(sequence_id=spec["tour_id"], **kwargs)


def table_signals():
    """The transformer of the table, unfitted. Its permeability class models
    are fitted once on the default tour's laser labels (tour 0) and used for
    every tour."""
    return PerceptionSignals(random_state=0, class_models="auto")


def signal_rows(recording, signals, *, tour_id, season, frames=None):
    """Table rows of ``recording`` (or of its frames ``frames``) with a fitted
    ``signals`` transformer."""
    frames = np.arange(len(recording)) if frames is None else np.asarray(frames)
    part = recording[frames]
    values = signals.transform(part)
    table = pd.DataFrame({
        "tour_id": np.full(len(frames), tour_id, dtype=np.int64),
        "season": season,
        "frame": frames.astype(np.int64),
        "time": np.asarray(part.time, dtype=float),
        "speed": np.asarray(part.speed, dtype=float),
        "moving": np.asarray(part.moving, dtype=np.int64),
        "zone": np.asarray(part.zone, dtype=np.int64),
    })
    for k, name in enumerate(signals.get_feature_names_out()):
        table[name] = values[:, k]
    return table[list(TABLE_COLUMNS)]


def make_signal_table(tours=TABLE_TOURS, *, n_jobs=None, verbose=False):
    """Simulate ``tours`` and compute the table of their signals.

    Parameters
    ----------
    tours : sequence of dict, default=TABLE_TOURS
        Keyword arguments of ``simulate_orchard_tour`` plus ``tour_id``; the
        first tour calibrates the permeability class models.
    n_jobs : int, default=None
        Parallel jobs of the perception transformer.
    verbose : bool, default=False
        Print progress.

    Returns
    -------
    table : pandas.DataFrame
        Columns :data:`TABLE_COLUMNS`, one row per frame, tours one after the
        other.
    """
    signals, parts = None, []
    for spec in tours:
        recording = simulate_table_tour(spec)
        if signals is None:
            signals = table_signals().set_params(n_jobs=n_jobs).fit(recording)
        parts.append(signal_rows(recording, signals, tour_id=spec["tour_id"],
                                 season=spec.get("season", "summer")))
        if verbose:
            print(f"tour {spec['tour_id']}: {len(recording)} frames")
    return pd.concat(parts, ignore_index=True)


def write_signal_table(path=TABLE_PATH, **kwargs):
    """Compute :func:`make_signal_table` and write it as (gzipped) CSV.

    The gzip header carries no time stamp, so the same table gives the same bytes.

    Returns
    -------
    path : pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    compression = {"method": "gzip", "mtime": 0} if path.suffix == ".gz" else None
    table = make_signal_table(**kwargs)
    with atomic_write(path, "wb") as handle:
        table.to_csv(handle, index=False, float_format="%.17g", compression=compression)
    return path
