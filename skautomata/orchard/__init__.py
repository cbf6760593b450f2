"""The orchard of the paper as a ready model.

* :func:`make_orchard_pipeline` -- the unfitted quantiser + automaton pipeline
  for the orchard's signals, driven by the motion input
* :func:`orchard_transition_mask` -- feasible zone changes per motion input:
  standing still keeps the zone, moving follows the map's adjacency
"""

from ._pipeline import make_orchard_pipeline, orchard_transition_mask

__all__ = ["make_orchard_pipeline", "orchard_transition_mask"]
from ._study import PAPER_METHODS, paper_findings  # noqa: F401 (the paper's study)
