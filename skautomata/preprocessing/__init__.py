"""Preprocessing of signal sequences: causal window features, in batch and streaming."""

from ._window import WindowFeatures, WindowStream

__all__ = ["WindowFeatures", "WindowStream"]
