"""Stage ``embed``: one image embedding per frame of the tracking camera.

The visual filter uses each sub-trajectory's first and last frame, the STRAP baseline every frame.
Backends (``pipeline.embedding``): ``objects`` (offline default: object colours around the effector,
effector masked, no weights), ``layout`` (coarse Lab colour layout plus the effector's image
position), ``dinov2`` (Dinov2Model from a local folder; ``pooling`` cls | mean, recorded).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Literal

import numpy as np

from pipeline.config import check
from pipeline.params import backend_view
from pipeline.embedding import EMBEDDER_MODULES, get_embedder
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of, log_kind
from pipeline.tracking.effector import EffectorColours
from schemas.artefact import Artefact
from schemas.layouts import EMBED


@dataclass(frozen=True)
class EmbedParams:
    backend: str = "objects"  # objects (offline default) | layout | dinov2
    camera: str = ""  # "" = "external" if present, else the first camera (as point/track)
    grid: int = 8  # layout: cells per side (D = 3 grid^2 + 2)
    effector_weight: float = 10.0  # layout: scale of the effector's normalised (x, y); 0 = layout only
    objects_sigmas_px: tuple[float, ...] = (10.0, 25.0)  # objects: Gaussian windows around the effector (at 128 px)
    objects_effector_weight: float = 2.0  # objects: scale of the effector's normalised (x, y); 0 = off
    dinov2_dir: str = ""  # dinov2: local folder with config.json + weights (e.g. facebook/dinov2-base)
    pooling: Literal["cls", "mean"] = "cls"  # dinov2: CLS token (HAND) or mean of patch tokens
    image_size: int = 224  # dinov2: input side, px (a multiple of the patch size 14)
    batch_size: int = 32  # dinov2: frames per forward pass
    # layout, objects: the effector's colour model. Not set here: the runner copies [stages.point]'s
    # fields of the same names (FROM_STAGES), so that the embedders find the effector the colour
    # pointer finds, and a changed colour model re-runs embed.
    effector: EffectorColours = field(default_factory=EffectorColours)  # set in [stages.point] (FROM_STAGES)

    # Which backend owns which field (pipeline/params.py): only the selected backend's enter the run key.
    BACKEND_FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {
        "layout": ("grid", "effector_weight", "effector"),
        "objects": ("objects_sigmas_px", "objects_effector_weight", "effector"),
        "dinov2": ("dinov2_dir", "pooling", "image_size", "batch_size"),
    }
    WEIGHT_FIELDS: ClassVar[tuple[str, ...]] = ("dinov2_dir",)  # keyed by the files' sha256, not the path
    # Fields filled from another stage's config section (pipeline/runner.py Plan.params): field ->
    # stage; the field is a dataclass, and that section's keys named like its fields fill it.
    FROM_STAGES: ClassVar[dict[str, str]] = {"effector": "point"}

    def __post_init__(self):
        check(self.backend in EMBEDDER_MODULES, f"backend must be one of {sorted(EMBEDDER_MODULES)}, got {self.backend!r}")
        check(1 <= self.grid <= 64, f"grid must be in [1, 64], got {self.grid}")
        check(self.effector_weight >= 0, f"effector_weight must be >= 0, got {self.effector_weight}")
        check(len(self.objects_sigmas_px) >= 1 and all(s > 0 for s in self.objects_sigmas_px),
              f"objects_sigmas_px must be one or more sizes > 0 px, got {self.objects_sigmas_px}")
        check(self.objects_effector_weight >= 0, f"objects_effector_weight must be >= 0, got {self.objects_effector_weight}")
        check(self.image_size >= 14, f"image_size must be >= 14, got {self.image_size}")
        check(self.batch_size >= 1, f"batch_size must be >= 1, got {self.batch_size}")


def run(p: EmbedParams, inputs) -> Artefact:
    ep = inputs["episode"]
    cam, frames = frames_of(ep, p.camera)
    emb = get_embedder(p.backend)(backend_view(p))
    e = emb.embed(frames, log_kind(ep))  # (T, D)
    return EMBED.artefact({"emb": np.ascontiguousarray(e, np.float32)}, {
        "backend": p.backend, "pooling": emb.pooling, "camera": cam, "dim": int(e.shape[1]),
        "kind": ep.meta.get("kind"), "preprocess": _preprocess_doc(p),
    })


def _preprocess_doc(p: EmbedParams) -> str:
    if p.backend == "dinov2":
        return f"resize to {p.image_size}x{p.image_size} bicubic, no crop, ImageNet mean/std"
    if p.backend == "objects":
        return (f"effector masked; HSV colour histogram weighted by Gaussians of {list(p.objects_sigmas_px)} px "
                f"(at 128 px) around the effector, L2-normalised per scale; plus (x / W, y / H) x {p.objects_effector_weight}")
    return (f"area-average to {p.grid}x{p.grid}, CIE Lab scaled to about [-1, 1]; plus the effector's "
            f"(x / W, y / H) x {p.effector_weight} from the colour detector")


STAGE = STAGES.add(Stage("embed", 2, EmbedParams, EMBED, run, doc=__doc__.splitlines()[0],
                         resources=lambda p: {"GPU": 1} if p["backend"] == "dinov2" else {}))  # Dask worker resource
