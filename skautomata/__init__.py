"""skautomata: stochastic-automaton classification with optimised signal quantisation.

The layout follows the method of Caponetti, Blas & Blanke:

* :mod:`skautomata.datasets`     raw recordings, simulator, real-data loaders
* :mod:`skautomata.perception`   perception signals from laser and stereo
* :mod:`skautomata.quantisation` the optimised quantiser (Sec. 3.3)
* :mod:`skautomata.automaton`    the stochastic automaton and its identification (Sec. 3.1, 3.4)
* :mod:`skautomata.inference`    compiled observer, smoother and Viterbi kernels (Sec. 3.2)
* :mod:`skautomata.benchmark`    the paper's comparison with SVMs, AdaBoost, a GHMM (Sec. 4.2)
* :mod:`skautomata.plotting`     figures in scikit-learn's Display style
"""

__version__ = "0.1.0.dev0"

# First, before any subpackage defines a cached numba kernel: importing must
# not fail because the package folder or the home folder is read-only.
from ._numba_cache import NumbaCacheWarning, ensure_numba_cache

ensure_numba_cache()

from .automaton import ImpossibleObservationWarning, StochasticAutomatonClassifier  # noqa: E402
from .quantisation import OptimisedQuantiser  # noqa: E402

__all__ = ["ImpossibleObservationWarning", "NumbaCacheWarning", "OptimisedQuantiser",
           "StochasticAutomatonClassifier", "__version__"]
