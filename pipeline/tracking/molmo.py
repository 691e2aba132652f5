"""``molmo`` pointer: Molmo-7B-D answers a pointing prompt with x/y as percentages of the image.

Weights come from a local folder (``stages.point.molmo_dir``; e.g. a snapshot of
allenai/Molmo-7B-D-0924), loaded through transformers with ``trust_remote_code`` (Molmo ships its
own modelling code in that folder), in bf16 on CUDA when present. An answer looks like
``<point x="61.5" y="40.4" alt="robot gripper">robot gripper</point>`` or, for several points,
``<points x1="..." y1="..." x2="..." ...>``; the first point is used. An answer without a point is
an error (PointerError), never skipped.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from pipeline.errors import MissingExtraError
from pipeline.tracking import POINTERS, Located, PointerError

PROMPTS = {"play": "Point to the robot gripper", "hand": "Point at the center of the hand"}

_NUM = r"(-?\d+(?:\.\d+)?)"
_POINT = re.compile(r"<points?\b[^>]*?\bx1?\s*=\s*\"" + _NUM + r"\"[^>]*?\by1?\s*=\s*\"" + _NUM + r"\"", re.S)
_XY_PLAIN = re.compile(r"\(\s*" + _NUM + r"\s*,\s*" + _NUM + r"\s*\)")


def parse_point(answer: str, width: int, height: int) -> tuple[float, float]:
    """Molmo's answer -> (x_px, y_px). Percentages of the image, pixel centre convention x = i."""
    m = _POINT.search(answer)
    if m is None:
        raise PointerError(
            f"Molmo's answer has no <point x=.. y=..> tag: {answer[:200]!r}. Fix: check the prompt "
            f"(stages.point.prompt_play / prompt_hand) or the weights in stages.point.molmo_dir"
        )
    xp, yp = float(m.group(1)), float(m.group(2))
    if not (0.0 <= xp <= 100.0 and 0.0 <= yp <= 100.0):
        raise PointerError(f"Molmo's point ({xp}, {yp}) is not a percentage in [0, 100]: {answer[:200]!r}")
    # percentage of the image extent [0, W] -> pixel-centre coordinates
    return xp / 100.0 * width - 0.5, yp / 100.0 * height - 0.5


class MolmoPointer:
    def __init__(self, p):
        self.p = p
        self._model = self._proc = None

    def _load(self):
        path = Path(self.p.molmo_dir).expanduser()
        if not self.p.molmo_dir or not (path / "config.json").is_file():
            raise PointerError(f"molmo_dir {str(path)!r} has no config.json. Fix: download Molmo-7B-D "
                               f"(e.g. huggingface-cli download allenai/Molmo-7B-D-0924 --local-dir DIR) "
                               f"and set stages.point.molmo_dir = DIR")
        try:
            import torch
            from transformers import AutoModelForCausalLM, AutoProcessor
        except ImportError as e:
            raise MissingExtraError("transformers", "models", "point backend 'molmo'") from e
        cuda = torch.cuda.is_available()
        dtype = torch.bfloat16 if cuda else torch.float32
        kw = dict(trust_remote_code=True, local_files_only=True)
        self._proc = AutoProcessor.from_pretrained(str(path), **kw)
        self._model = AutoModelForCausalLM.from_pretrained(str(path), dtype=dtype, **kw)
        self._model.to("cuda" if cuda else "cpu").eval()
        return torch

    def ask(self, image: np.ndarray, prompt: str) -> str:
        """One generation; returns Molmo's decoded answer text."""
        torch = self._load() if self._model is None else __import__("torch")
        from PIL import Image
        from transformers import GenerationConfig

        inputs = self._proc.process(images=[Image.fromarray(image)], text=prompt)
        dev = next(self._model.parameters()).device
        inputs = {k: v.to(dev).unsqueeze(0) for k, v in inputs.items()}
        if "images" in inputs:
            inputs["images"] = inputs["images"].to(next(self._model.parameters()).dtype)
        with torch.inference_mode():
            out = self._model.generate_from_batch(
                inputs, GenerationConfig(max_new_tokens=64, stop_strings="<|endoftext|>"),
                tokenizer=self._proc.tokenizer)
        return self._proc.tokenizer.decode(out[0, inputs["input_ids"].size(1):], skip_special_tokens=True)

    def locate(self, frames: np.ndarray, frame: int, kind: str) -> Located:
        prompt = self.p.prompt_play if kind == "play" else self.p.prompt_hand
        H, W = frames.shape[1:3]
        answer = self.ask(frames[frame], prompt)
        x, y = parse_point(answer, W, H)
        return Located(frame, x, y, prompt, f"molmo answer {answer[:80]!r}")


POINTERS.add("molmo", MolmoPointer)
