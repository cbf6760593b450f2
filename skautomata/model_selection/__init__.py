"""Choosing a model for a table of your own, and scoring it the way it will be used.

* :class:`SequenceModelSelector` -- the simplest candidate unless another is clearly
  better on held-out whole training sequences, refitted on all rows
  (:class:`UncertainSelectionWarning` when the folds cannot tell)
* :func:`default_candidates` -- the paper's quantised automata and the automaton
  over a gradient-boosting and over a logistic classifier

The scorers that score a sequence model per test sequence inside scikit-learn's
own model selection are :func:`skautomata.metrics.sequence_scorer`.
"""

from ._candidates import default_candidates
from ._selector import PARALLEL_FROM_ROWS, SequenceModelSelector, UncertainSelectionWarning

__all__ = ["PARALLEL_FROM_ROWS", "SequenceModelSelector", "UncertainSelectionWarning",
           "default_candidates"]
