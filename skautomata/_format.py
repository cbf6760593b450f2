"""How measured numbers are written in reports: one place, so every table reads alike."""

from __future__ import annotations

import numpy as np


def mean_std(mean, std, digits=3) -> str:
    """``"0.950 ± 0.004"``; the mean alone when the spread is unknown; ``"n/a"`` for no mean.

    Examples
    --------
    >>> mean_std(0.95, 0.0041), mean_std(0.95, float("nan")), mean_std(float("nan"), 0.1)
    ('0.950 ± 0.004', '0.950', 'n/a')
    """
    if not np.isfinite(mean):
        return "n/a"
    return f"{mean:.{digits}f} ± {std:.{digits}f}" if np.isfinite(std) else f"{mean:.{digits}f}"


def duration(seconds) -> str:
    """Milliseconds below a second, else seconds; ``"n/a"`` for no time.

    Examples
    --------
    >>> duration(0.0123), duration(2.5), duration(float("nan"))
    ('12.3 ms', '2.50 s', 'n/a')
    """
    if not np.isfinite(seconds):
        return "n/a"
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"
