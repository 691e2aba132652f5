"""``dinov2`` embedder: ``transformers.Dinov2Model`` from a local folder (no download).

Preprocessing: the whole frame is resized to ``image_size`` x ``image_size`` (bicubic, no centre
crop, so the scene's edges count), scaled to [0, 1] and normalised with the ImageNet mean/std.
Pooling (recorded in the artefact): ``cls`` = the final-layer-normed CLS token (HAND's choice,
768-d for ViT-B/14), ``mean`` = the mean of the patch tokens. Runs on CUDA when present.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from pipeline.embedding import EMBEDDERS, EmbedderError
from pipeline.errors import MissingExtraError

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def preprocess(frames: np.ndarray, size: int) -> np.ndarray:
    """(T, H, W, 3) uint8 -> (T, 3, size, size) float32, ImageNet-normalised."""
    out = np.empty((len(frames), size, size, 3), np.float32)
    for i, f in enumerate(frames):
        img = f if f.shape[:2] == (size, size) else cv2.resize(f, (size, size), interpolation=cv2.INTER_CUBIC)
        out[i] = img.astype(np.float32) / 255.0
    out = (out - np.array(IMAGENET_MEAN, np.float32)) / np.array(IMAGENET_STD, np.float32)
    return np.ascontiguousarray(out.transpose(0, 3, 1, 2))  # (T, 3, size, size)


class Dinov2Embedder:
    def __init__(self, p):
        self.p = p
        self.pooling = p.pooling
        self._model = None
        self.dim = None

    @classmethod
    def with_model(cls, p, model) -> "Dinov2Embedder":
        """An embedder around an already built ``Dinov2Model`` (random weights in benchmarks and tests)."""
        import torch

        e = cls(p)
        e._device = "cuda" if torch.cuda.is_available() else "cpu"
        e._model = model.to(e._device).eval()
        e.dim = int(model.config.hidden_size)
        return e

    @property
    def device(self) -> str:
        return getattr(self, "_device", "cpu")

    def _load(self):
        path = Path(self.p.dinov2_dir).expanduser()
        if not self.p.dinov2_dir or not (path / "config.json").is_file():
            raise EmbedderError(f"dinov2_dir {str(path)!r} has no config.json. Fix: download the weights "
                                f"(e.g. huggingface-cli download facebook/dinov2-base --local-dir DIR) and set "
                                f"stages.embed.dinov2_dir = DIR")
        try:
            import torch
            from transformers import Dinov2Model
        except ImportError as e:
            raise MissingExtraError("transformers", "models", "embedder 'dinov2'") from e
        self._device = "cuda" if torch.cuda.is_available() else "cpu"
        self._model = Dinov2Model.from_pretrained(str(path), local_files_only=True).to(self._device).eval()
        self.dim = int(self._model.config.hidden_size)
        patch = int(self._model.config.patch_size)
        if self.p.image_size % patch:
            raise EmbedderError(f"image_size {self.p.image_size} is not a multiple of the patch size {patch}. "
                                f"Fix: set stages.embed.image_size to e.g. {patch * 16}")

    def embed(self, frames: np.ndarray, kind: str = "play") -> np.ndarray:  # kind: unused
        if self._model is None:
            self._load()
        import torch

        out = []
        for i in range(0, len(frames), self.p.batch_size):
            x = torch.from_numpy(preprocess(frames[i:i + self.p.batch_size], self.p.image_size)).to(self._device)
            with torch.inference_mode():
                h = self._model(pixel_values=x).last_hidden_state  # (B, 1 + N, D), final layer norm applied
            e = h[:, 0] if self.pooling == "cls" else h[:, 1:].mean(dim=1)  # (B, D)
            out.append(e.float().cpu().numpy())
        return np.concatenate(out).astype(np.float32)


EMBEDDERS.add("dinov2", Dinov2Embedder)
