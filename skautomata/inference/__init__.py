"""Online use of a fitted automaton: the streaming observer and a safe model file for the robot.

The compiled filter, smoother and Viterbi kernels that both use live in the
private core below :mod:`skautomata.automaton`.
"""

from .explaining import explain
from .model_file import TRUSTED_TYPES, ModelFileError, StoredArrays, load_model, save_model
from .observer import RecursiveObserver
from .plotting import plot_belief
from .replay import plot_replay, replay_command, replay_log

__all__ = ["ModelFileError", "RecursiveObserver", "StoredArrays", "TRUSTED_TYPES", "explain",
           "load_model", "plot_belief", "plot_replay", "replay_command", "replay_log",
           "save_model"]
