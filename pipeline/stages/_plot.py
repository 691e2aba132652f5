"""Shared by the report stages: headless matplotlib and figure -> PNG bytes as an artefact array."""
from __future__ import annotations

import io

import numpy as np


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed); imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png_array(fig, dpi: int | None = None) -> np.ndarray:
    """Render ``fig`` as PNG, close it, and return the file bytes as a uint8 (B,) array."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    pyplot().close(fig)
    return np.frombuffer(buf.getvalue(), np.uint8).copy()
