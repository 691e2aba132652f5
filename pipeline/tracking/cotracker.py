"""``cotracker3`` tracker: CoTracker3 offline, from a local source folder and checkpoint.

LICENCE: CoTracker3's code and weights are CC-BY-NC-4.0 (non-commercial use only). Nothing is
downloaded here: ``stages.track.cotracker_src`` is a local clone of facebookresearch/co-tracker (or
its torch-hub cache folder, with hubconf.py) and ``stages.track.cotracker_ckpt`` the
``scaled_offline.pth`` state dict, read with ``torch.load(weights_only=True)``. Runs on CUDA when
present. The query is (t, x, y) at the query frame; ``backward_tracking`` gives the two-way track;
visibility is the model's own (threshold 0.9 inside CoTracker's predictor).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import MissingExtraError
from pipeline.tracking import TRACKERS, TrackerError


class CoTracker3:
    def __init__(self, p):
        self.p = p
        self._model = None

    def _load(self):
        try:
            import torch
        except ImportError as e:  # pragma: no cover - torch is a core dependency
            raise MissingExtraError("torch", "models", "tracker 'cotracker3'") from e
        src, ckpt = Path(self.p.cotracker_src).expanduser(), Path(self.p.cotracker_ckpt).expanduser()
        if not self.p.cotracker_src or not (src / "hubconf.py").is_file():
            raise TrackerError(f"cotracker_src {str(src)!r} has no hubconf.py. Fix: git clone "
                               f"https://github.com/facebookresearch/co-tracker DIR and set stages.track.cotracker_src")
        if not self.p.cotracker_ckpt or not ckpt.is_file():
            raise TrackerError(f"cotracker_ckpt {str(ckpt)!r} is not a file. Fix: download scaled_offline.pth "
                               f"(huggingface.co/facebook/cotracker3) and set stages.track.cotracker_ckpt")
        model = torch.hub.load(str(src), "cotracker3_offline", source="local", pretrained=False)
        state = torch.load(str(ckpt), map_location="cpu", weights_only=True)
        model.model.load_state_dict(state)
        self._device = "cuda" if torch.cuda.is_available() else "cpu"
        self._model = model.to(self._device).eval()
        return torch

    def track(self, frames: np.ndarray, query_frame: int, xy_px, kind: str = "play", appearance: dict | None = None):
        torch = self._load() if self._model is None else __import__("torch")
        T = len(frames)
        if not 0 <= query_frame < T:
            raise TrackerError(f"query frame {query_frame} outside [0, {T}). Fix: re-run the point stage")
        video = torch.from_numpy(np.ascontiguousarray(frames)).permute(0, 3, 1, 2)[None].float()  # (1, T, 3, H, W)
        q = torch.tensor([[[float(query_frame), float(xy_px[0]), float(xy_px[1])]]])  # (1, 1, 3) (t, x, y)
        with torch.no_grad():
            tracks, vis = self._model(video.to(self._device), queries=q.to(self._device), backward_tracking=True)
        xy = tracks[0, :, 0].float().cpu().numpy()  # (T, 2) px
        visible = vis[0, :, 0].bool().cpu().numpy()  # (T,)
        xy[~visible] = np.nan
        visible[query_frame], xy[query_frame] = True, np.asarray(xy_px, np.float32)
        return xy.astype(np.float32), visible


TRACKERS.add("cotracker3", CoTracker3)
