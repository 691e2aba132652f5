"""The policy tests' torch-thread fixture; the synthetic episodes are ``pipeline.policy.synthetic``."""
from __future__ import annotations

import pytest
import torch

from pipeline.policy.synthetic import THREADS


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Tiny models gain nothing from threads; on a shared, loaded CPU OpenMP spinning made them ~40x slower."""
    n = torch.get_num_threads()
    torch.set_num_threads(THREADS)
    yield
    torch.set_num_threads(n)
