"""What a retrieval method reads: its settings and, for the oracle, the ground truth.

``RetrievalSettings`` is the typed seam between the ``retrieve`` stage and the methods
(``methods.py``): the stage builds it from its params (``RetrieveParams``, where every field's
default and its reason live) and the methods read nothing else. Which method runs
(``method``) and how the best K are kept (``per_query``) stay with the stage.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from pipeline.config import check
from schemas.artefact import Artefact

# How the S-DTW and visual costs join when rerank > 0 (RetrieveParams.fusion says what each does)
FUSIONS = ("sum", "product")


@dataclass(frozen=True)
class RetrievalSettings:
    m: int  # visually filtered play segments per hand sub-trajectory
    k: int  # retrieved windows per sub-trajectory (or per demo): the best Q*k are backtracked
    normalize: bool  # divide S-DTW costs by the query length
    seed: int  # the random baseline's seed
    resample_step: float  # arc-length step of the paths before S-DTW (image units); 0 = raw steps
    first_weight: float  # C_visual's first-frame term
    contact_weight: float  # C_visual's contact-frame term (0 = off)
    touch_weight: float  # C_visual's touched-colour term (0 = off)
    tip_gate: float  # the touched colours' tip part only where K play tips share its colour (0 = off)
    moved_weight: float  # C_visual's term on whether the touched object stayed (stage touch's moved; 0 = off)
    rerank: float  # final cost = S-DTW/mean + rerank * C_visual/mean (0 = filter only)
    fusion: str  # how rerank joins the costs: "sum" (above) or "product" (S-DTW/mean x (C_visual/mean)^rerank)
    tail_weight: float  # the query's tail matched alone, added to its S-DTW cost (0 = off)
    tail_lead: int  # the tail starts this many resampled steps before the query's contact point
    warp_x_scale: tuple[float, ...]  # view warps (warps.py); all empty = the identity only
    warp_y_scale: tuple[float, ...]
    warp_shear: tuple[float, ...]
    warp_rot_deg: tuple[float, ...]
    warp_penalty: float  # a warped copy's cost x (1 + warp_penalty x strength)
    vf_min_gap: float  # the visual filter's fallback gap (0 = always filter)

    def __post_init__(self):
        check(self.m >= 1, f"m must be >= 1, got {self.m}")
        check(self.k >= 1, f"k must be >= 1, got {self.k}")
        check(self.first_weight >= 0, f"first_weight must be >= 0, got {self.first_weight}")
        check(self.contact_weight >= 0, f"contact_weight must be >= 0 (0 = off), got {self.contact_weight}")
        check(self.touch_weight >= 0, f"touch_weight must be >= 0 (0 = off), got {self.touch_weight}")
        check(self.moved_weight >= 0, f"moved_weight must be >= 0 (0 = off), got {self.moved_weight}")
        check(0 <= self.tip_gate <= 1, f"tip_gate must be in [0, 1] (0 = off), got {self.tip_gate}")
        check(self.rerank >= 0, f"rerank must be >= 0 (0 = visual filter only), got {self.rerank}")
        check(self.fusion in FUSIONS, f"fusion must be one of {list(FUSIONS)}, got {self.fusion!r}")
        check(self.tail_weight >= 0, f"tail_weight must be >= 0 (0 = off), got {self.tail_weight}")
        check(self.tail_lead >= 0, f"tail_lead must be >= 0 resampled steps, got {self.tail_lead}")
        check(self.tail_weight == 0 or self.resample_step > 0,
              "tail_weight > 0 needs resample_step > 0: the tail is cut in resampled steps. Fix: set "
              "[stages.retrieve] resample_step (0.02 is the sim's) or tail_weight = 0")
        check(self.resample_step >= 0, f"resample_step must be >= 0 (0 = off), got {self.resample_step}")
        check(all(-90 <= r <= 90 for r in self.warp_rot_deg), f"warp_rot_deg must be in [-90, 90], got {self.warp_rot_deg}")
        check(all(0 < v <= 4 for v in self.warp_x_scale), f"warp_x_scale must be in (0, 4], got {self.warp_x_scale}")
        check(all(0 < v <= 4 for v in self.warp_y_scale), f"warp_y_scale must be in (0, 4], got {self.warp_y_scale}")
        check(all(abs(v) <= 2 for v in self.warp_shear), f"warp_shear must be in [-2, 2], got {self.warp_shear}")
        check(self.warp_penalty >= 0, f"warp_penalty must be >= 0, got {self.warp_penalty}")
        check(0 <= self.vf_min_gap < 1, f"vf_min_gap must be in [0, 1), got {self.vf_min_gap}")

    @classmethod
    def of(cls, params: Any) -> "RetrievalSettings":
        """The settings in ``params`` (an object with these fields among others, e.g. ``RetrieveParams``)."""
        return cls(**{f.name: getattr(params, f.name) for f in dataclasses.fields(cls)})


@dataclass(frozen=True)
class GroundTruth:
    """Ground truth for the ``oracle`` (for scale only; no other method reads it)."""

    play: Mapping[str, Artefact] | None = None  # {log id: groundtruth} of the play logs
    hand: Artefact | None = None  # the demo's groundtruth
