"""Fixtures shared by every test folder (this folder is on sys.path for its helpers)."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
