"""tokens: the frozen base policy's observation tokens at every frame of one play log.

An adapter fine-tune never changes the encoders, so what they make of a play frame depends only on
the base and the frame. This stage computes it once per (base, play log), and every fine-tune on
that base -- each demo, method and seed, and `hand adapt` on a new demo -- reads the windows it
needs from here instead of loading the logs' frames and re-running the conv encoders (6 s of
a 27 s `hand adapt`; 63 episodes, 930 MB, for a cook fine-tune). Fine-tunes that train the encoders
(from scratch, encoder LoRA) still take the episodes.

The tokens are bit-identical to the ones a fine-tune computed from frames before this stage
existed, so the adapters are too (tests/stages/test_tokens.py), except where that computation
met a batch of fewer than 16 samples (``MIN_CHUNK``: other CPU kernels, other last bits).
"""
from __future__ import annotations

from dataclasses import dataclass

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import EPISODE, OBS_TOKENS


MIN_CHUNK = 16  # frames: CPU kernels for smaller batches give other last bits (~1e-7), so none is that small


def chunks(n: int, batch: int) -> list[tuple[int, int]]:
    """[start, end) batches of ``batch`` frames over n, a remainder under ``MIN_CHUNK`` joined to the
    batch before it: a frame's tokens then do not depend on where the log's length cuts the batches."""
    cuts = list(range(0, n, batch)) + [n]
    if len(cuts) > 2 and cuts[-1] - cuts[-2] < MIN_CHUNK:
        del cuts[-2]
    return list(zip(cuts[:-1], cuts[1:]))


@dataclass(frozen=True)
class TokensParams:
    # torch CPU threads (kernels split reductions by thread count: the same count gives the same bits)
    threads: int = 1
    batch: int = 512  # frames per encoder pass: memory only (see MIN_CHUNK)

    def __post_init__(self):
        check(self.threads >= 1, f"threads must be >= 1, got {self.threads}")
        check(self.batch >= MIN_CHUNK, f"batch must be >= {MIN_CHUNK} (smaller batches take other CPU kernels, "
                                       f"whose last bits differ), got {self.batch}")


def run(p: TokensParams, inputs) -> Artefact:
    import torch  # lazy imports: torch stays out of planning

    from pipeline.policy.data import check_episode, episode_samples
    from pipeline.policy.goal import GOAL_KEY, with_goals
    from pipeline.policy.io import digest, load_policy
    from pipeline.policy.train import torch_threads

    base, ep = inputs["base"].require("policy"), inputs["episode"].require(EPISODE.name)
    lid = str(ep.meta.get("log_id", "?"))
    if ep.meta.get("kind") not in (None, "play"):
        raise StageError(f"tokens: log {lid[:12]} is a {ep.meta.get('kind')} log; only play logs have policy "
                         "frames and actions. Fix: list it under [dataset] play, or not at all")
    model, norm = load_policy(base)
    cfg = model.cfg
    if GOAL_KEY in cfg.proprio_keys:  # the base reads the goal cue: the log's own (stage goal)
        ep = with_goals({lid: ep}, {lid: inputs["goal"]} if "goal" in inputs else None)[lid]
    check_episode(lid, ep, cfg.cameras, cfg.proprio_keys)
    s = episode_samples(ep, cfg.cameras, cfg.image_size, cfg.chunk, proprio=cfg.proprio_keys)
    frames, proprio = torch.from_numpy(s.frames), torch.from_numpy(norm.proprio(s.proprio))
    with torch_threads(p.threads), torch.no_grad():
        obs = torch.cat([model.obs_tokens(frames[a:b], proprio[a:b])
                         for a, b in chunks(len(s), p.batch)])  # (T, T_obs, D)
    return OBS_TOKENS.artefact({"obs": obs.numpy(), "action": ep.arrays["action"].astype("float32")},
                               {"base_digest": digest(base.arrays), "log_id": lid, "n_obs_tokens": int(obs.shape[1]),
                                "d_model": int(obs.shape[2]), "threads": p.threads})


def check_tokens(tokens: dict[str, Artefact], base: Artefact) -> None:
    """Every log's tokens must come from ``base`` (a fine-tune on another base's tokens would train on
    features its encoders never make)."""
    from pipeline.policy.io import digest

    want = digest(base.arrays)
    for lid, t in tokens.items():
        t.require(OBS_TOKENS.name)
        if t.meta.get("base_digest") != want:
            raise StageError(f"observation tokens of play log {lid[:12]} were computed with another base policy. "
                             "Fix: re-run `hand run tokens` on the current pretrain output")


STAGE = STAGES.add(Stage("tokens", 2, TokensParams, OBS_TOKENS, run,
                         doc="the frozen base's observation tokens at every play frame, shared by every adapter fine-tune"))
