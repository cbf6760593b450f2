"""Inference with a fitted automaton: compiled filter, smoother and Viterbi; online observer."""

from .observer import RecursiveObserver
from .plotting import plot_belief

__all__ = ["RecursiveObserver", "plot_belief"]
