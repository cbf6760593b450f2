"""Data: raw sensor recordings, simulated tours, real public logs, synthetic demos.

* :func:`simulate_orchard_tour` -- raw laser scans and stereo clouds of a tractor
  touring a simulated orchard (the paper's Fig. 2), with true zones.
* :func:`make_orchard_world`, :class:`OrchardWorld`, :func:`simulate_laser_scan`,
  :func:`simulate_stereo_cloud` -- the simulator's parts, for custom worlds.
* :func:`load_carmen_log` -- real 2-D laser logs in CARMEN format (not shipped: from the
  data folder, see :func:`get_data_home`, or a mirror).
* :func:`load_occupancy` -- the UCI Occupancy Detection sequences (shipped, CC BY 4.0).
* :func:`load_wall_following` -- the UCI Wall-Following Robot Navigation recording (shipped,
  CC BY 4.0).
* :func:`fetch_file` -- a real data file from the data folder, else downloaded with a
  deadline, a size cap and its checksum.
* :func:`load_orchard_signals` -- the perception signals of simulated tours, precomputed.
* :func:`make_quantisation_demo` -- the synthetic data of the paper's Fig. 9.
* :func:`plot_orchard_tour` -- the map with the tour coloured by zone (Fig. 2).
"""

from ._carmen import load_carmen_log
from ._fetch import DataDownloadError, fetch_file
from ._laser import scan_angles, simulate_laser_scan
from ._occupancy import load_occupancy
from ._orchard import simulate_orchard_tour
from ._paths import get_data_home
from ._plotting import plot_orchard_tour
from ._recording import (HIT_FOLIAGE, HIT_GROUND, HIT_NAMES, HIT_NOTHING, HIT_PERSON,
                         HIT_STRUCTURE, HIT_TRUNK, SensorRecording)
from ._rosbag import load_rosbag
from ._signals import ORCHARD_SIGNALS, load_orchard_signals
from ._stereo import simulate_stereo_cloud
from ._synthetic import make_quantisation_demo
from ._wall_following import load_wall_following
from ._world import (SEASONS, ZONE_ADJACENCY, ZONE_NAMES, OrchardWorld, Person,
                     make_orchard_world)

__all__ = [
    "HIT_FOLIAGE", "HIT_GROUND", "HIT_NAMES", "HIT_NOTHING", "HIT_PERSON", "HIT_STRUCTURE",
    "HIT_TRUNK", "ORCHARD_SIGNALS", "SEASONS", "ZONE_ADJACENCY", "ZONE_NAMES", "OrchardWorld",
    "Person", "DataDownloadError", "SensorRecording", "fetch_file", "get_data_home",
    "load_carmen_log", "load_occupancy",
    "load_orchard_signals", "load_rosbag", "load_wall_following",
    "make_orchard_world", "make_quantisation_demo", "plot_orchard_tour", "scan_angles",
    "simulate_laser_scan", "simulate_orchard_tour", "simulate_stereo_cloud",
]
