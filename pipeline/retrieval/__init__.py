"""Retrieval: the S-DTW engine, the visual filter, top-K selection, weights and the methods.

``from pipeline.retrieval import subsequence_dtw``; its definition is in ``sdtw.py``.

- ``_kernels.py``: the numba kernels (references packed across SIMD lanes, one call for all).
- ``sdtw.py``: the public S-DTW API and the packed-row fast path ``align_ranges``.
- ``visual.py``: C_visual (first + last frame embedding distance) and top M.
- ``resample.py``: optional arc-length resampling of paths (speed normalisation).
- ``select.py``: top K over every hand sub-trajectory, overlapping windows removed.
- ``weights.py``: exp(-C) rescaled into [0.01, 100] (the normalisation is documented there).
- ``methods.py``: hand, hand_no_vf, strap, random, oracle.
- ``index.py``: index parts per play log and their concatenation.
- ``labels.py`` / ``scoring.py``: ground-truth relevance and the report's numbers (scoring only).
- ``synthetic.py``: a toy world of artefacts for tests and the benchmark.
"""
from pipeline.retrieval.sdtw import AlignmentInputError, subsequence_dtw

__all__ = ["AlignmentInputError", "subsequence_dtw"]
