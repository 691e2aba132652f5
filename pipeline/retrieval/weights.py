"""Loss weights of the retrieved set: exp(-cost), rescaled into [W_MIN, W_MAX] = [0.01, 100].

The normalisation is taken over the union of every query of one demo, i.e. over the K
retrieved windows together (one set, one scale), in three steps:

1. scale-free costs: c_i = C_i / mean_j(C_j)  (the paper's "normalisation term from the sum of
   costs": C_i * K / sum_j C_j), so the weights do not depend on the units of the paths;
2. e_i = exp(-c_i);
3. linear min-max onto [0.01, 100]: the best match gets 100, the worst 0.01.

Degenerate sets (one window, all costs equal, or a zero mean cost) get weight 1 everywhere.
"""
from __future__ import annotations

import numpy as np

W_MIN, W_MAX = 0.01, 100.0


def cost_weights(cost: np.ndarray) -> np.ndarray:
    """(K,) S-DTW costs (lower is better) -> (K,) float64 weights in [0.01, 100]."""
    c = np.asarray(cost, np.float64)
    if c.size == 0:
        return np.zeros(0, np.float64)
    mean = float(c.mean())
    if c.size == 1 or not np.isfinite(mean) or mean <= 0 or np.ptp(c) == 0:
        return np.ones_like(c)
    e = np.exp(-c / mean)
    w = W_MIN + (e - e.min()) / (e.max() - e.min()) * (W_MAX - W_MIN)
    return np.clip(w, W_MIN, W_MAX)
