"""Optimised signal quantisation (Sec. 3.3): continuous signals to discrete levels."""

from .plotting import plot_quantisation
from .quantiser import OptimisedQuantiser

__all__ = ["OptimisedQuantiser", "plot_quantisation"]
