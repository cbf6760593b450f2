import numpy as np
import pytest

from perception_frames import scene_recording


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def scene():
    return scene_recording()
