import warnings

import numpy as np
import pytest

warnings.filterwarnings("ignore", message=".*pkg_resources.*")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
