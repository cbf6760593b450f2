"""Inference with a fitted automaton: compiled filter, smoother and Viterbi; online observer;
a safe model file for the robot."""

from ._model_file import ModelFileError, load_model, save_model
from .observer import RecursiveObserver
from .plotting import plot_belief

__all__ = ["ModelFileError", "RecursiveObserver", "load_model", "plot_belief", "save_model"]
