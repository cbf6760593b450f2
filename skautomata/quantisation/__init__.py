"""Optimised signal quantisation (Sec. 3.3): continuous signals to discrete levels."""

from .quantiser import OptimisedQuantiser

__all__ = ["OptimisedQuantiser"]
