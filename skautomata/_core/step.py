"""One compiled forward step with the belief kept between calls: the online observer's core."""

from __future__ import annotations

import numpy as np

from .kernels import KernelModel, _forward_outputs, _make_forward, _sizes
from .recovery import RecoveryMode

_ONE_STEP = np.array([0, 1], dtype=np.int64)
_MODES = tuple(RecoveryMode)


class OneStepFilter:
    """Runs the forward kernel on one step at a time, from a carried prediction.

    The kernel is the batch filter's own (compiled once per table count), so
    a sequence of :meth:`step` calls gives exactly the batch rows.

    Parameters
    ----------
    model : KernelModel
    """

    def __init__(self, model: KernelModel):
        self.model = model
        self.n_states = int(model.P0.shape[0])
        self._kernels = {}
        self._buffers = _forward_outputs(1, self.n_states, 1, True, False)

    def step(self, W, V, O, prediction):
        """One update from ``prediction`` (P(z_k | past), unnormalised allowed).

        Returns
        -------
        belief, next_prediction : ndarray of shape (n_states,)
            Copies: P(z_k | past and w_k) and P(z_{k+1} | past and w_k).
        log_likelihood : float
            log P(w_k | past), without the frame's log scale.
        mode : RecoveryMode
        """
        model = self.model
        key = O.shape[0]
        kernel = self._kernels.get(key)
        if kernel is None:
            _sizes(model, W, O)
            kernel = self._kernels[key] = _make_forward(bool(model.has_sparse), True, False,
                                                        self.n_states, key)
        filtered, predicted, loglik, mode, final = self._buffers
        kernel(W, V, _ONE_STEP, O, model.T, model.Td, model.P0, prediction, *model.sparse,
               filtered, predicted, loglik, mode, final)
        # copies: the buffers are reused by the next step (the kernel clips to 1 already)
        return filtered[0].copy(), final[0].copy(), float(loglik[0]), _MODES[mode[0]]
