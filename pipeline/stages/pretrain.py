"""pretrain: behaviour cloning of the task-agnostic base policy on every play episode.

Output: a ``policy`` artefact of kind "base" (full state dict as safetensors arrays, config,
normalisation stats, training summary). Same seed + data + step budget + ``threads`` ->
bit-identical weights on one machine: the schedule follows steps only, and ``max_seconds`` is a
guard that stops a runaway run and marks it (summary ``capped``; the policy report flags it).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.policy.config import PolicyConfig, TrainingParams
from pipeline.stage import STAGES, Stage, TaskContext
from schemas.artefact import Artefact
from schemas.layouts import POLICY


@dataclass(frozen=True)
class PretrainParams(TrainingParams):
    # model (action and proprio sizes come from the data)
    cameras: tuple[str, ...] = ("external", "over_shoulder")
    image_size: int = 64  # px the 128 px views are resized to
    chunk: int = 5  # actions per query: 1 s at 5 Hz
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 3
    ff_dim: int = 512
    tokens_per_view: int = 4
    keypoints: int = 32  # spatial-softmax keypoints per view (one extra token)
    kp_norm: bool = True  # z-scored heat maps with a learned temperature (see PolicyConfig)
    colour_keypoints: bool = True  # weight-free colour-blob centroids as one more token per view
    proprio: tuple[str, ...] = ("joint_pos_rad", "joint_vel_rad_s")  # episode arrays -> the proprio token
    # the goal cue (pipeline/policy/goal.py): "touch_colour" adds 'target_px' (stage goal) to proprio, so
    # the base learns to go where the cue says (dev seeds: experiments/oracle_goal.py); "none" is the paper's base
    goal: Literal["none", "touch_colour"] = "touch_colour"
    conv_channels: tuple[int, ...] = (16, 32, 64)
    # training (the shared block: pipeline/policy/config.py TrainingParams; the defaults that differ)
    steps: int = 3000  # ~32 epochs of the 40 x 150 demo play set at batch 64
    max_seconds: float = 3600.0  # guard only (0 = none): stops and flags the run; 3000 steps took 920-1600 s on the 2-core VM
    lr: float = 1e-3
    # torch CPU threads (results are bit-identical only at the same count). 1: on a shared 2-core
    # machine 2 threads took 3.8x (loaded) the time per step of 1 (bench/bench_train_threads.py)
    threads: int = 1

    def __post_init__(self):
        super().__post_init__()  # the training block
        from pipeline.policy.goal import GOAL_KEY, GOALS
        check(self.goal in GOALS, f"goal must be one of {GOALS}, got {self.goal!r}")
        check(GOAL_KEY not in self.proprio, f"proprio must not name {GOAL_KEY!r}: set goal = \"touch_colour\" instead")
        self.policy_config(1, 1)  # validates the model fields

    def policy_config(self, proprio_dim: int, action_dim: int) -> PolicyConfig:
        return PolicyConfig(cameras=tuple(self.cameras), image_size=self.image_size, proprio_dim=proprio_dim,
                            action_dim=action_dim, chunk=self.chunk, d_model=self.d_model, n_heads=self.n_heads,
                            n_layers=self.n_layers, ff_dim=self.ff_dim, conv_channels=tuple(self.conv_channels),
                            tokens_per_view=self.tokens_per_view, keypoints=self.keypoints, kp_norm=self.kp_norm,
                            colour_keypoints=self.colour_keypoints,
                            proprio_keys=self.proprio_keys)

    @property
    def proprio_keys(self) -> tuple[str, ...]:
        from pipeline.policy.goal import GOAL_KEY
        return tuple(self.proprio) + ((GOAL_KEY,) if self.goal != "none" else ())


def run(p: PretrainParams, inputs, ctx: TaskContext = TaskContext()) -> Artefact:
    import torch  # lazy imports: torch stays out of planning
    from pipeline.policy.data import Normaliser, norm_stats, play_samples
    from pipeline.policy.io import policy_artefact, state_arrays
    from pipeline.policy.model import ChunkPolicy, n_params
    from pipeline.policy.train import train
    from pipeline.policy.goal import with_goals
    episodes = {lid: ep for lid, ep in inputs["episodes"].items() if ep.meta.get("kind", "play") == "play"}
    if not episodes:
        raise StageError("pretrain: no play episodes: the store's play-set snapshot (`hand playset show`) names none "
                         "of the play logs ingested here. Fix: add play logs to [dataset] play and run ingest; for "
                         "another play folder in this store, `hand playset advance` (or give it a store of its own, "
                         "--store)")
    goal = None
    if p.goal != "none":
        episodes = with_goals(episodes, inputs.get("goals"))
        goal = {"kind": p.goal, "camera": _goal_camera(inputs["goals"], episodes)}
    data = play_samples(episodes, tuple(p.cameras), p.image_size, p.chunk, p.proprio_keys)
    cfg = p.policy_config(data.proprio.shape[1], data.target.shape[2])
    torch.manual_seed(p.seed)
    model = ChunkPolicy(cfg)
    stats = norm_stats(data)
    summary = train(model, list(model.parameters()), data, Normaliser(stats), p.train_spec(), desc="pretrain",
                    progress=ctx.progress)
    summary.update(episodes=len(episodes), params=n_params(model))
    return policy_artefact("base", state_arrays(model.state_dict()), cfg, stats, summary,
                           **({"goal": goal} if goal else {}))


def _goal_camera(goals, episodes) -> str:
    """The one camera every play log's goal cue was read in (evaluation locates the demo's colour there)."""
    cams = sorted({str(goals[lid].meta.get("camera")) for lid in episodes})
    if len(cams) != 1:
        raise StageError(f"pretrain: the play logs' goal cues come from different cameras {cams}. "
                         "Fix: track every play log in one camera ([stages.track] camera)")
    return cams[0]


STAGE = STAGES.add(Stage("pretrain", 4, PretrainParams, POLICY, run,
                         doc="behaviour cloning of the base chunk policy on all play data",
                         resources={"GPU": 1}, takes_context=True))  # Dask worker resource (runs on CPU where no worker has one)
