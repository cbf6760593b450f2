"""Random labelled sequences for the model tests."""

import numpy as np


def random_sequences(rng, n, n_states=3, n_outputs=2, n_levels=3, n_inputs=0, dwell=0.8):
    """Labelled random sequences: a sticky Markov chain, outputs noisy in the state."""
    y = np.empty(n, dtype=np.int64)
    y[0] = rng.integers(n_states)
    for k in range(1, n):
        y[k] = y[k - 1] if rng.random() < dwell else rng.integers(n_states)
    outputs = (y[:, None] + rng.integers(0, 2, size=(n, n_outputs))) % n_levels
    if n_inputs:
        moving = rng.integers(0, n_inputs, size=n)
        return np.column_stack([moving, outputs]), y
    return outputs, y
