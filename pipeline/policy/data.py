"""Training samples from episodes: all play frames (pretrain) or retrieved windows (fine-tune).

A sample is one frame t of an episode: the views at t, the proprioception at t, and the target
chunk ``action[t : t + K]`` (the action in force at frames t..t+K-1), masked where it runs past the
episode's end -- short tails are kept, not dropped. Windows are [start, end): END EXCLUSIVE.
An adapter fine-tune reads the frozen base's observation tokens of each play log instead of its
frames (``retrieved_token_samples``; the ``tokens`` stage computes them once per log and base).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from pipeline.errors import StageError
from pipeline.policy.config import PolicyConfig
from pipeline.policy.control import proprio_vector, resize_frames  # noqa: F401 - torch-free, shared with deploy
from schemas.artefact import Artefact

STD_FLOOR = 1e-2  # a constant dimension (e.g. an unused joint) is not blown up by 1 / std


@dataclass
class Samples:
    frames: np.ndarray  # (N, V, S, S, 3) uint8; (N, 0) when ``obs`` stands in for them
    proprio: np.ndarray  # (N, J) float32, raw proprio_keys arrays concatenated (rad, rad/s); (N, 0) with ``obs``
    target: np.ndarray  # (N, K, A) float32, raw actions
    mask: np.ndarray  # (N, K) bool, False past the episode end
    weight: np.ndarray  # (N,) float32 loss weight, mean 1 over the set
    obs: np.ndarray | None = None  # (N, T_obs, D) float32 the frozen base's observation tokens, if cached

    def __len__(self) -> int:
        return len(self.target)


DEFAULT_PROPRIO = PolicyConfig().proprio_keys  # one source of truth for the default proprio arrays


def check_episode(lid: str, ep: Artefact, cameras: tuple[str, ...], proprio: tuple[str, ...] = DEFAULT_PROPRIO) -> None:
    from pipeline.policy.kinematics import EE_KEY

    for k in [*proprio, "action"] + [f"frames/{c}" for c in cameras]:
        if k not in ep.arrays and not (k == EE_KEY and "joint_pos_rad" in ep.arrays):
            raise StageError(f"episode {lid[:12]}: array {k!r} is missing (has {sorted(ep.arrays)}). "
                             "Fix: only play logs with joints, actions and every policy camera can train a policy")


def chunk_targets(action: np.ndarray, starts: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """action (T, A), starts (n,) -> targets (n, K, A) and mask (n, K); beyond T repeats the last action, masked."""
    t = len(action)
    idx = starts[:, None] + np.arange(k)[None, :]  # (n, K) frame indices
    mask = idx < t
    return action[np.minimum(idx, t - 1)].astype(np.float32), mask


def episode_samples(ep: Artefact, cameras: tuple[str, ...], size: int, k: int,
                    start: int = 0, end: int | None = None, weight: float = 1.0,
                    proprio: tuple[str, ...] = DEFAULT_PROPRIO) -> Samples:
    """Samples for frames [start, end) of one episode."""
    act = ep.arrays["action"]  # (T, A)
    end = len(act) if end is None else end
    frames = np.stack([resize_frames(ep.arrays[f"frames/{c}"][start:end], size) for c in cameras], 1)  # (n, V, S, S, 3)
    tgt, mask = chunk_targets(act, np.arange(start, end), k)
    n = end - start
    return Samples(frames, proprio_vector(ep.arrays, proprio)[start:end], tgt, mask, np.full(n, weight, np.float32))


def concat(parts: list[Samples]) -> Samples:
    if not parts:
        raise StageError("no training samples (empty episodes or no retrieved windows). "
                         "Fix: check that the play logs ingested and that retrieval returned windows")
    s = Samples(*(np.concatenate([getattr(p, f) for p in parts]) for f in
                  ("frames", "proprio", "target", "mask", "weight")),
                obs=None if parts[0].obs is None else np.concatenate([p.obs for p in parts]))
    s.weight = (s.weight / s.weight.mean()).astype(np.float32)  # mean 1: the loss is (1/N) sum w_i L_i
    return s


def play_samples(episodes: Mapping[str, Artefact], cameras: tuple[str, ...], size: int, k: int,
                 proprio: tuple[str, ...] = DEFAULT_PROPRIO) -> Samples:
    parts = []
    for lid in sorted(episodes):
        check_episode(lid, episodes[lid], cameras, proprio)
        parts.append(episode_samples(episodes[lid], cameras, size, k, proprio=proprio))
    return concat(parts)


def _windows(retrieved: Artefact, logs: Mapping[str, Artefact], frames_of, what: str):
    """-> [(log id, start, end, weight)] of the retrieved windows, each checked against its log in
    ``logs`` (``frames_of(artefact)`` = the log's frame count; ``what`` names the artefact kind)."""
    log_ids = retrieved.meta["log_ids"]
    li, win, w = retrieved.arrays["log_index"], retrieved.arrays["window"], retrieved.arrays["weight"]
    out = []
    for j in range(len(li)):
        lid = log_ids[int(li[j])]
        if lid not in logs:
            raise StageError(f"retrieved window {j} names play log {lid[:12]}, which has no {what}. "
                             "Fix: rebuild the index and retrieval from the current play set")
        s, e, t = int(win[j, 0]), int(win[j, 1]), frames_of(logs[lid])
        if not (0 <= s < e <= t):
            raise StageError(f"retrieved window {j} [{s}, {e}) lies outside log {lid[:12]} "
                             f"({t} frames). Fix: rebuild retrieval for this play set")
        out.append((lid, s, e, float(w[j])))
    return out


def retrieved_samples(retrieved: Artefact, episodes: Mapping[str, Artefact], cameras: tuple[str, ...],
                      size: int, k: int, uniform: bool = False, proprio: tuple[str, ...] = DEFAULT_PROPRIO) -> Samples:
    """One sample per frame of every retrieved window, weighted by the window's retrieval weight."""
    wins = _windows(retrieved, episodes, lambda ep: len(ep.arrays["action"]), "episode")
    for lid in sorted({lid for lid, *_ in wins}):
        check_episode(lid, episodes[lid], cameras, proprio)
    return concat([episode_samples(episodes[lid], cameras, size, k, s, e, 1.0 if uniform else w, proprio)
                   for lid, s, e, w in wins])


def retrieved_token_samples(retrieved: Artefact, tokens: Mapping[str, Artefact], k: int,
                            uniform: bool = False) -> Samples:
    """``retrieved_samples`` from each log's cached observation tokens (schema ``obs_tokens``)
    instead of its frames: the same targets, masks and weights, with ``obs`` in place of the views."""
    parts = []
    for lid, s, e, w in _windows(retrieved, tokens, lambda t: len(t.arrays["action"]), "observation tokens"):
        tok = tokens[lid]
        tgt, mask = chunk_targets(tok.arrays["action"], np.arange(s, e), k)
        n = e - s
        parts.append(Samples(np.zeros((n, 0), np.uint8), np.zeros((n, 0), np.float32), tgt, mask,
                             np.full(n, 1.0 if uniform else w, np.float32), obs=tok.arrays["obs"][s:e]))
    return concat(parts)


def norm_stats(s: Samples) -> dict[str, list[float]]:
    a = s.target[:, 0]  # (N, A) every frame's own action
    return {"proprio_mean": s.proprio.mean(0).tolist(), "proprio_std": np.maximum(s.proprio.std(0), STD_FLOOR).tolist(),
            "action_mean": a.mean(0).tolist(), "action_std": np.maximum(a.std(0), STD_FLOOR).tolist()}


class Normaliser:
    def __init__(self, stats: Mapping[str, list[float]]):
        self.pm, self.ps = (np.asarray(stats[k], np.float32) for k in ("proprio_mean", "proprio_std"))
        self.am, self.as_ = (np.asarray(stats[k], np.float32) for k in ("action_mean", "action_std"))

    def proprio(self, q: np.ndarray) -> np.ndarray:
        return ((q - self.pm) / self.ps).astype(np.float32)

    def action(self, a: np.ndarray) -> np.ndarray:
        return ((a - self.am) / self.as_).astype(np.float32)

    def unaction(self, a_n: np.ndarray) -> np.ndarray:
        return a_n * self.as_ + self.am
