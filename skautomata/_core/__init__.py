"""The compiled inference core: filter, smoother and Viterbi over one kernel model.

Private, below :mod:`skautomata.automaton`: it knows nothing of output models
or estimators. An output model turns rows into a :class:`Frame` (W, O) and
its fitted tables into a :class:`KernelModel`; the kernels do the rest.
"""

from .evidence import column_rows, leave_one_out, log_posterior_terms, summarise
from .frame import Frame, powers
from .kernels import (KernelModel, forward_backward, forward_filter, state_values, step_matrix,
                      truth_log_loss, viterbi)
from .parallel import over_sequences
from .recovery import RecoveryMode
from .step import OneStepFilter

__all__ = ["Frame", "KernelModel", "OneStepFilter", "RecoveryMode", "column_rows",
           "forward_backward", "forward_filter", "leave_one_out", "log_posterior_terms",
           "over_sequences", "powers", "state_values", "step_matrix", "summarise",
           "truth_log_loss", "viterbi"]
