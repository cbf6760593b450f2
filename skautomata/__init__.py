"""skautomata: stochastic-automaton classification with optimised signal quantisation.

The layout follows the method of Caponetti, Blas & Blanke, bottom-up (each
layer imports only the ones above it in this list):

* :mod:`skautomata.datasets`     raw recordings, simulator, real-data loaders
* :mod:`skautomata.perception`   perception signals from laser and stereo
* :mod:`skautomata.metrics`      calibration and scores of probabilistic predictions
* :mod:`skautomata.plotting`     figures in scikit-learn's Display style
* :mod:`skautomata.quantisation` the optimised quantiser (Sec. 3.3)
* :mod:`skautomata.preprocessing` causal window features of signal sequences, batch and streaming
* :mod:`skautomata.automaton`    the stochastic automaton, its output models and identification
  (Sec. 3.1, 3.4), over the compiled filter, smoother and Viterbi kernels (Sec. 3.2)
* :mod:`skautomata.inference`    online use: the streaming observer and a safe model file
* :mod:`skautomata.diagnosis`    fault alarms and decisions from the observer
* :mod:`skautomata.orchard`      the paper's orchard study: its pipeline and findings
* :mod:`skautomata.benchmark`    the comparison harness and its main job (Sec. 4.2)
* :mod:`skautomata.cli`          the ``skautomata`` console script (``python -m skautomata``)
"""

#: The installed version of the package.
__version__ = "0.1.0"

# First, before any subpackage defines a cached numba kernel: importing must
# not fail because the package folder or the home folder is read-only.
from ._numba_cache import NumbaCacheWarning, ensure_numba_cache

ensure_numba_cache()

from .automaton import ImpossibleObservationWarning, StochasticAutomatonClassifier  # noqa: E402
from .quantisation import OptimisedQuantiser  # noqa: E402

__all__ = ["ImpossibleObservationWarning", "NumbaCacheWarning", "OptimisedQuantiser",
           "StochasticAutomatonClassifier", "__version__"]
