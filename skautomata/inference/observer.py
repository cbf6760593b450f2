"""Online use of a fitted automaton: one observation at a time, as on the robot."""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ._kernels import forward_filter

_ONE_STEP = np.array([0, 1], dtype=np.int64)


class RecursiveObserver:
    """The recursive observer of Eq. 1-2, stepped one row at a time.

    Holds the predicted belief P(z_{k+1} | k) between calls, so each
    :meth:`update` costs one compiled step whatever the history length.
    Gives exactly the rows of ``predict_proba`` on the same sequence.

    Parameters
    ----------
    automaton : StochasticAutomatonClassifier
        A fitted automaton.

    Attributes
    ----------
    belief : ndarray of shape (n_states,)
        The current prediction for the next step (P(z_0) after a reset).
    last_mode : int
        Recovery mode of the last update (0 normal, 1 restarted, 2 ignored).

    Examples
    --------
    >>> import numpy as np
    >>> from skautomata import StochasticAutomatonClassifier
    >>> X = np.array([[0], [0], [1], [1], [0], [1]])
    >>> y = np.array([0, 0, 1, 1, 0, 1])
    >>> automaton = StochasticAutomatonClassifier().fit(X, y)
    >>> obs = automaton.observer()
    >>> online = np.vstack([obs.update(row) for row in X])
    >>> bool(np.allclose(online, automaton.predict_proba(X)))
    True
    """

    def __init__(self, automaton):
        check_is_fitted(automaton)
        self.automaton = automaton
        self._model = automaton.behaviour_
        self.reset()

    def _check_model(self):
        if self.automaton.behaviour_ is not self._model:
            raise RuntimeError("the automaton was refitted after this observer was made; "
                               "make a new one with automaton.observer()")

    def reset(self):
        """Forget the past: the belief returns to the initial distribution."""
        self._check_model()
        self.belief = self._model.initial.copy()
        self.last_mode = 0
        return self

    def update(self, x) -> np.ndarray:
        """Take one observation row (inputs and outputs) and return P(z_k | k).

        Parameters
        ----------
        x : array-like of shape (n_features_in_,)

        Returns
        -------
        proba : ndarray of shape (n_states,)
        """
        self._check_model()
        frame, V, _ = self.automaton._prepare(np.asarray(x).reshape(1, -1), None)
        filtered, _, _, mode, final = forward_filter(
            frame.W, V, _ONE_STEP, frame.O, self._model.kernel, self.belief)
        self.belief = final[0]
        self.last_mode = int(mode[0])
        return filtered[0]
