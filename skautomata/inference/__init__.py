"""Inference with a fitted automaton: compiled filter, smoother and Viterbi; online observer."""

from .observer import RecursiveObserver

__all__ = ["RecursiveObserver"]
