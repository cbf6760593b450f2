"""What the observer did at a step: the documented recovery rule, as named values."""

from __future__ import annotations

from enum import IntEnum


class RecoveryMode(IntEnum):
    """The observer's treatment of one step (the ``mode`` of ``filter()`` and the kernels).

    Attributes
    ----------
    NORMAL
        The observation was explained by the predicted belief: a normal update.
    RESTARTED
        The observation was impossible under the predicted belief: the
        observer restarted from the initial distribution and corrected with it.
    IGNORED
        No state at all could produce the observation: it was ignored (the
        belief is propagated by the transitions alone).

    Examples
    --------
    >>> from skautomata.automaton import RecoveryMode
    >>> RecoveryMode(1).name
    'RESTARTED'
    >>> RecoveryMode.IGNORED == 2
    True
    """

    NORMAL = 0
    RESTARTED = 1
    IGNORED = 2
