"""Data: raw sensor recordings, simulated tours, real public logs, synthetic demos."""

from ._recording import HIT_NAMES, SensorRecording
from ._synthetic import make_quantisation_demo

__all__ = ["HIT_NAMES", "SensorRecording", "make_quantisation_demo"]
