"""Perception signals of Sec. 2.3 from raw laser scans and stereo point clouds.

Each transformer takes a :class:`~skautomata.datasets.SensorRecording` (or a
list of them) and gives one row per frame:

* :class:`GroundPlaneSignal`             ``y_gp``, visible ground plane
* :class:`ObstacleSignal`                ``y_o``, obstacle voxels
* :class:`LinearStructureSignal`         ``y_ls``, fences, walls, hedges
* :class:`FreeSpaceSignal`               ``y_fs``, area spanned by the scan
* :class:`VegetationPermeabilitySignal`  ``y_vp``, share of foliage returns
* :class:`PerceptionSignals`             all five as named columns

:func:`make_signal_table` / :func:`write_signal_table` rebuild the table that
:func:`skautomata.datasets.load_orchard_signals` ships.
"""

from ._base import SIGNAL_NAMES
from ._free_space import free_space
from ._geometry import Plane, fit_plane_ransac, heron_areas, strongest_line
from ._permeability import DEFAULT_MODELS, PermeabilityModels, saliency_features
from ._signal_table import make_signal_table, write_signal_table
from ._signals import PerceptionSignals
from ._transformers import (FreeSpaceSignal, GroundPlaneSignal, LinearStructureSignal,
                            ObstacleSignal, VegetationPermeabilitySignal)

__all__ = [
    "DEFAULT_MODELS", "FreeSpaceSignal", "GroundPlaneSignal", "LinearStructureSignal",
    "ObstacleSignal", "PerceptionSignals", "PermeabilityModels", "Plane",
    "SIGNAL_NAMES", "VegetationPermeabilitySignal", "fit_plane_ransac", "free_space",
    "heron_areas", "make_signal_table", "saliency_features", "strongest_line",
    "write_signal_table",
]
