"""Pictures of the method in scikit-learn's Display style.

Each display is built by a class method -- ``from_estimator`` (a fitted
estimator and, where needed, data), ``from_predictions`` (probabilities
already computed) or ``from_data`` (a table of signals) -- which computes
the values to draw, keeps them as attributes and calls ``plot(ax=...)``;
``plot`` stores the matplotlib objects (``ax_``, ``figure_``, the lines and
patches) so a picture can be restyled or checked afterwards.

* :class:`QuantisationDisplay` -- class PDFs/CDFs of one signal with the initial
  and merged levels, each shaded by its dominant state (Fig. 10-12).
* :class:`SignalDensityDisplay` -- every signal's density per zone, NaN share shown (Fig. 12).
* :class:`AutomatonGraphDisplay` -- states and transition probabilities per input.
* :class:`BeliefDisplay` -- the belief over time against the truth, low confidence
  and recoveries marked; optionally the path on the map (Fig. 2).
* :class:`ReliabilityDisplay` -- calibration of the confidence, several models at once.
* :class:`EvidenceDisplay` -- the belief over time above each signal's evidence for the
  leading state against the runner-up, changes and alarms marked.

matplotlib is imported only when something is drawn.
"""

from ._belief import BeliefDisplay
from ._evidence import EvidenceDisplay
from ._graph import AutomatonGraphDisplay
from ._quantisation import QuantisationDisplay
from ._reliability import ReliabilityDisplay
from ._signals import SignalDensityDisplay

__all__ = ["AutomatonGraphDisplay", "BeliefDisplay", "EvidenceDisplay", "QuantisationDisplay",
           "ReliabilityDisplay", "SignalDensityDisplay"]
