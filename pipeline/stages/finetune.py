"""finetune: LoRA-adapt the base policy to one demo's retrieved play windows.

Only the adapters train: the base is frozen (``requires_grad=False``) and only adapter tensors
reach AdamW, so the base's weights are bit-identical afterwards (a test checks). The
encoder is frozen too, so an adapter trains on the observation tokens the ``tokens`` stage computed
once per play log (input ``tokens``); given ``episodes`` instead, it computes them from the frames,
with the same bits. From scratch and encoder LoRA need the frames. Each sample's loss is weighted
by its window's retrieval weight (``weighting="retrieval"``, HAND) or not (``"uniform"``,
HAND-CW). ``from_scratch=True`` trains a fresh full policy on the same data (HAND without
pretraining); its output is kind "full".
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


from pipeline.config import check
from pipeline.errors import StageError
from pipeline.policy.config import TrainingParams, config_from_dict
from pipeline.stage import STAGES, Stage, TaskContext
from pipeline.stages.trainset import as_trainset
from schemas.artefact import Artefact
from schemas.layouts import POLICY


@dataclass(frozen=True)
class FinetuneParams(TrainingParams):
    weighting: Literal["retrieval", "uniform"] = "retrieval"
    from_scratch: bool = False
    rank: int = 8
    alpha: float = 8.0
    encoder_lora: bool = False  # also adapt each view's keypoint conv + projection (conv maps cached)
    # adapter-only steps on cached tokens, ~50 ms each on one CPU core (batch 64). On the goal-cue base
    # 100 (~16 epochs of 25 windows) did as well as 300 on dev seeds at a third of the time
    # (experiments/goal_finetune_dev.out § v1, of 30: close 28 vs 21, press 26 vs 25, reach 25 vs 27); before the
    # goal cue 300 matched 600 (docs/findings/policy.md)
    steps: int = 100
    max_seconds: float = 300.0  # guard only (0 = none): stops and flags the run; 100 steps take ~6-15 s
    lr: float = 3e-3  # LoRA tolerates a higher rate than full training
    # torch CPU threads; fine-tunes run side by side in the worker pool, so one each (more made
    # OpenMP oversubscribe the 2-core CPU, ~20x slower). Bit-identical adapters need the same count.
    threads: int = 1
    augment_px: int = 4  # only used from scratch (a frozen encoder sees cached tokens)

    def __post_init__(self):
        check(self.rank >= 1, f"rank must be >= 1, got {self.rank}")
        check(self.alpha > 0, f"alpha must be > 0, got {self.alpha}")
        super().__post_init__()  # the training block


def training_set(p: FinetuneParams, inputs):
    """-> (base, its PolicyConfig, the Samples of the retrieved windows, the meta a fine-tuned policy
    carries): what every fine-tune trains on (also experiments/oracle_finetune.py's diagnostics)."""
    from pipeline.policy.data import retrieved_samples, retrieved_token_samples  # lazy: torch stays out of planning
    from pipeline.policy.goal import GOAL_KEY, with_goals
    from pipeline.stages.tokens import check_tokens

    base, retrieved = inputs["base"].require("policy"), as_trainset(inputs["retrieved"])
    cfg = config_from_dict(base.meta["config"])
    uniform = p.weighting == "uniform"
    if "episodes" in inputs:
        episodes = inputs["episodes"]
        if GOAL_KEY in cfg.proprio_keys:  # the base reads the goal cue: each log's own (stage goal)
            episodes = with_goals(episodes, inputs.get("goals"))
        data = retrieved_samples(retrieved, episodes, cfg.cameras, cfg.image_size, cfg.chunk,
                                 uniform=uniform, proprio=cfg.proprio_keys)
    elif p.from_scratch or p.encoder_lora:
        raise StageError("finetune: from_scratch and encoder_lora train the encoders, so they need the play "
                         "frames (input `episodes`), not cached observation tokens. Fix: wire the node with "
                         "In('episodes', 'ingest', 'listed', by='retrieved') (dags/graph.py POLICY_METHODS)")
    else:
        check_tokens(inputs["tokens"], base)
        data = retrieved_token_samples(retrieved, inputs["tokens"], cfg.chunk, uniform=uniform)
    extra = {"task": retrieved.meta.get("task"), "retrieval": retrieved.meta.get("method"),
             "weighting": p.weighting, "windows": int(len(retrieved.arrays["window"]))}
    return base, cfg, data, extra


def run(p: FinetuneParams, inputs, ctx: TaskContext = TaskContext()) -> Artefact:
    import torch  # lazy imports: torch stays out of planning
    from pipeline.policy.data import Normaliser
    from pipeline.policy.io import digest, load_policy, policy_artefact, state_arrays
    from pipeline.policy.lora import adapter_parameters, adapter_state, add_lora, trainable_share
    from pipeline.policy.model import ChunkPolicy
    from pipeline.policy.train import train
    base, cfg, data, extra = training_set(p, inputs)
    norm = Normaliser(base.meta["norm"])
    if p.from_scratch:
        torch.manual_seed(p.seed)
        model = ChunkPolicy(cfg)
        summary = train(model, list(model.parameters()), data, norm, p.train_spec(cache_obs=False), desc="finetune (scratch)",
                        progress=ctx.progress)
        return policy_artefact("full", state_arrays(model.state_dict()), cfg, base.meta["norm"], summary, **extra)
    model, _ = load_policy(base)
    add_lora(model, p.rank, p.alpha, encoder=p.encoder_lora, seed=p.seed)  # seeded A init (issue 11)
    share = trainable_share(model)
    summary = train(model, adapter_parameters(model), data, norm, p.train_spec(cache_obs=True), desc="finetune",
                    progress=ctx.progress)
    summary["trainable_share"] = share
    return policy_artefact("adapter", state_arrays(adapter_state(model)), cfg, base.meta["norm"], summary,
                           lora={"rank": p.rank, "alpha": p.alpha, **({"encoder": True} if p.encoder_lora else {})}, base_digest=digest(base.arrays), **extra)


STAGE = STAGES.add(Stage("finetune", 4, FinetuneParams, POLICY, run,
                         doc="LoRA fine-tune of the base policy on retrieved windows, loss weighted by retrieval",
                         resources={"GPU": 1}, takes_context=True))  # Dask worker resource (runs on CPU where no worker has one)
