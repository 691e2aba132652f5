"""evaluate: seeded closed-loop rollouts of a policy on the demo's task in the simulated world.

Trial i resets the world with seed ``seed + replica * trials + i``, so every method meets the same
initial states; fine-tune seed k of the benchmark is evaluated with ``replica = k`` (dags/graph.py),
so its trials are new states, shared by every method. ``policy = "blind"`` runs the env's blind
scripted baseline (sim/blind.py: the object regions' centres, never the objects): the chance level.
Each trial also records scoring diagnostics from sim state when the env gives them
(``closest_xy_m``: the tool centre's closest xy approach to the task's object; ``z_gap_m``: its
height above that point then). A trial succeeds when the task's detector fires within the horizon; ``progress`` is the
world's partial success in [0, 1] (for ``cook``: the share of its subtasks done) and
``subtasks`` counts per-subtask successes. In a task group (the affordances world) every trial is
also scored by the group's other detectors (``rival/<task>``, meta ``rivals``): which behaviour the
policy did, the demo-swap confusion that report_policy tabulates. The first ``record_trials`` rollouts keep their views
(resized to ``record_size``) for the Rerun recording. The world is the demo's (``demo_world``: the
episode's or demo_task's ``world``, from the demo's own metadata record; none = the kitchen), never
a param, so the kitchen's run keys are unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.policy.envs import ENVS, make_env, task_horizon
from pipeline.policy.goal import GOAL_KEY
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import EVALUATION

if TYPE_CHECKING:
    from pipeline.policy.data import Normaliser
    from pipeline.policy.model import ChunkPolicy


@dataclass(frozen=True)
class EvaluateParams:
    # "base": the pretrained policy alone; "onnx": the adapter exported (`hand export onnx`) and run by the
    # torch-free runtime only (pipeline/deploy/), which must succeed trial for trial where "adapter" does
    policy: Literal["adapter", "base", "blind", "onnx"] = "adapter"
    env: str = "kitchen"
    trials: int = 10
    seed: int = 10_000  # trial i uses seed + replica * trials + i; dev range (sim/seeds.py); the benchmark uses test
    replica: int = 0  # fine-tune seed index: shifts the trial seeds by replica * trials
    horizon: int = 0  # steps at 5 Hz; 0 = the task's default
    execution: Literal["ensemble", "replay"] = "ensemble"  # temporal ensembling, or open-loop chunks
    ensemble_m: float = 0.1  # temporal-ensemble decay, weight exp(-m * rank)
    ensemble_newest_first: bool = False  # rank 0 = the newest prediction (False: ACT's oldest-first)
    ensemble_gripper: bool = True  # average the gripper command too (False: the newest prediction's)
    image_size: int = 128  # world render size (the play logs' size)
    record_trials: int = 1
    record_size: int = 64  # px of the kept rollout views

    def __post_init__(self):
        check(self.env in ENVS, f"env must be one of {ENVS.names()}, got {self.env!r}")
        check(self.trials >= 1, f"trials must be >= 1, got {self.trials}")
        check(self.replica >= 0, f"replica must be >= 0, got {self.replica}")
        check(self.horizon >= 0, f"horizon must be >= 0 (0 = task default), got {self.horizon}")
        check(self.ensemble_m >= 0, f"ensemble_m must be >= 0, got {self.ensemble_m}")
        check(0 <= self.record_trials <= self.trials,
              f"record_trials must be in [0, trials={self.trials}], got {self.record_trials}")


def method_label(p: EvaluateParams, adapter: Artefact | None) -> str:
    if p.policy == "blind":
        return "blind"
    if p.policy == "base" or adapter is None:
        return "base"
    if adapter.meta.get("kind") == "full":
        return "scratch"
    if adapter.meta.get("weighting") == "uniform":
        return "uniform"
    return {"hand": "hand", "hand_no_vf": "no_vf", "strap": "strap"}.get(adapter.meta.get("retrieval"), "hand")


def run(p: EvaluateParams, inputs) -> Artefact:
    import torch  # lazy imports: torch stays out of planning
    from pipeline.policy.io import load_policy
    demo = inputs["demo"]
    task = demo.meta.get("task")
    if not task:
        raise StageError("evaluate: the demo (episode or demo_task) has no task in its metadata (MCAP metadata "
                         "'hand_demo' key 'task'). Fix: record the demo with its task name")
    if p.policy == "blind":
        return _evaluate(p, EvalInputs(demo=demo, task=task))
    adapter = None if p.policy == "base" else inputs.get("adapter")
    if p.policy in ("adapter", "onnx") and adapter is None:
        raise StageError(f"evaluate: policy={p.policy!r} needs an 'adapter' input. Fix: set policy = \"base\"")
    from pipeline.policy.train import torch_threads
    model, norm = load_policy(inputs["base"], adapter)
    torch.manual_seed(p.seed)
    with torch_threads(1):  # batch-1 inference: one thread each, so parallel evaluations do not contend
        return _evaluate(p, EvalInputs(demo=demo, task=task, model=model, norm=norm, base=inputs["base"],
                                       adapter=adapter, goal=inputs.get("goal")))


def goal_env(env, base: Artefact, goal: Artefact | None):
    """``env`` with the demo's goal cue in every observation (pipeline/policy/goal.py)."""
    from pipeline.policy.goal import Cue, GoalEnv
    if goal is None:
        raise StageError("evaluate: the base policy reads a goal cue (proprio 'target_px'), and this evaluation "
                         "has no `goal` input (the demo's touched colour). Fix: wire In('goal', 'goal') into the "
                         "evaluate node (dags/graph.py), or pretrain with [stages.pretrain] goal = \"none\"")
    goal.require("goal")
    if goal.meta.get("colour_bin") is None:
        raise StageError("evaluate: the goal artefact holds no colour_bin (it is a play log's, not a hand demo's). "
                         "Fix: evaluate on a hand demo")
    return GoalEnv.from_cue(env, Cue.from_meta(goal.meta), str(base.meta.get("goal", {}).get("camera") or "external"))


def onnx_actor(p: EvaluateParams, model, norm, base: Artefact, goal: Artefact | None):
    """The policy exported as `hand export onnx` writes it (LoRA merged, the metadata from ``p`` and the goal),
    loaded by the runtime (one thread): an ``act(obs)`` for ``rollout`` that sees no torch module."""
    import tempfile
    from pathlib import Path

    from pipeline.deploy import ObsActor, Policy
    from pipeline.export.onnx import export_onnx, runtime_meta
    from pipeline.policy.merge import merge_lora

    meta = runtime_meta(base.meta, None if goal is None else goal.meta, p)
    with tempfile.TemporaryDirectory(prefix="hand-onnx-") as tmp:  # the session holds the model once loaded
        path = export_onnx(merge_lora(model), norm, Path(tmp) / "policy.onnx", meta)
        return ObsActor(Policy.load(path, threads=1))


def demo_world(demo: Artefact) -> str:
    """The world the demo was recorded in (its episode's or demo_task's ``world``; none = the kitchen):
    every method rolls out there, so one config evaluates kitchen and affordances demos alike."""
    return str(demo.meta.get("world") or "kitchen")


@dataclass(frozen=True)
class EvalInputs:
    """What one evaluation rolls out: the demo's task, and the policy (none: the blind baseline)."""

    demo: Artefact  # the demo episode (or demo_task): its task and log id
    task: str  # the demo's task, as the world names it
    model: ChunkPolicy | None = None  # the loaded ChunkPolicy (base with the adapter merged in); None = blind baseline
    norm: Normaliser | None = None  # its action and proprio normalisation
    base: Artefact | None = None  # the base policy artefact (its goal cue camera, its training summary)
    adapter: Artefact | None = None  # the fine-tuned policy artefact, or None for the base alone
    goal: Artefact | None = None  # the demo's goal cue (its touched colour), when the base reads one


def _evaluate(p: EvaluateParams, e: EvalInputs) -> Artefact:
    from pipeline.policy.model import resize_frames  # lazy imports: torch stays out of planning
    from pipeline.policy.rollout import ChunkRunner, rollout
    demo, task, adapter, model, base, goal = e.demo, e.task, e.adapter, e.model, e.base, e.goal
    world = demo_world(demo)
    if model is None:  # blind: the env's scripted baseline
        env = make_env(p.env, p.image_size, ("external", "over_shoulder"), world)
        if not hasattr(env, "blind_actor"):
            raise StageError(f"evaluate: env {p.env!r} has no blind baseline (blind_actor). "
                             "Fix: evaluate policy = \"blind\" only in the simulator's worlds (env \"kitchen\")")
        runner = env.blind_actor(p.seed)
    elif p.policy == "onnx":  # the exported file, through the runtime alone: it locates the goal cue itself
        env = make_env(p.env, p.image_size, model.cfg.cameras, world)
        if GOAL_KEY in model.cfg.proprio_keys:
            goal_env(env, base, goal)  # its checks of the goal input only
        runner = onnx_actor(p, model, e.norm, base, goal)
    else:
        runner = ChunkRunner(model, e.norm, p.execution, p.ensemble_m, p.ensemble_newest_first, p.ensemble_gripper)
        env = make_env(p.env, p.image_size, model.cfg.cameras, world)
        if GOAL_KEY in model.cfg.proprio_keys:  # the base reads the goal cue: the demo's touched colour
            env = goal_env(env, base, goal)
    horizon = p.horizon or task_horizon(p.env, task)
    first = p.seed + p.replica * p.trials
    succ, prog, steps, subtasks, diags, rivals, switched = [], [], [], {}, {}, {}, []
    arrays: dict[str, np.ndarray] = {}
    for i in range(p.trials):
        r = rollout(env, runner, task, first + i, horizon, keep_frames=i < p.record_trials)
        succ.append(r.success)
        prog.append(r.progress)
        steps.append(r.steps)
        for name, v in r.diagnostics.items():
            diags.setdefault(name, []).append(v)
        for name, ok in r.subtasks.items():
            subtasks[name] = subtasks.get(name, 0) + int(bool(ok))
        for name, ok in r.rivals.items():
            rivals.setdefault(name, []).append(bool(ok))
        switched.append(r.switched_at)
        if i < p.record_trials:
            for cam, fr in r.frames.items():
                arrays[f"rollout/{i}/frames/{cam}"] = resize_frames(fr, p.record_size)
            arrays[f"rollout/{i}/action"] = r.actions
            arrays.update({f"rollout/{i}/{k}": v for k, v in r.trace.items()})  # a sequenced cue's timeline
    if hasattr(env, "close"):
        env.close()
    arrays.update(success=np.array(succ, bool), progress=np.array(prog, np.float32), steps=np.array(steps, np.int32),
                  seed=np.arange(first, first + p.trials, dtype=np.int64))
    arrays.update({f"diag/{k}": np.array(v, np.float32) for k, v in diags.items()})  # (trials,) m, scoring only
    arrays.update({f"rival/{k}": np.array(v, bool) for k, v in rivals.items()})  # (trials,) the sibling task done
    if any(switched):  # (trials, most switches) the sequencer's switch steps, -1 padded
        width = max(len(v) for v in switched)
        arrays["switch_step"] = np.array([v + [-1] * (width - len(v)) for v in switched], np.int32)
    trained = [a.meta.get("train", {}) for a in (base, adapter) if a is not None]
    return EVALUATION.artefact(arrays, {
        "task": task, "method": method_label(p, adapter), "trials": p.trials, "successes": int(sum(succ)),
        "subtasks": subtasks, "horizon": horizon, "seeds": [first, first + p.trials], "execution": p.execution,
        "replica": p.replica, "finetune_seed": adapter.meta.get("train", {}).get("seed") if adapter is not None else None,
        "train_capped": any(t.get("capped", False) for t in trained), "demo_log": demo.meta.get("log_id"),
        "goal_colour_bin": None if goal is None or model is None or GOAL_KEY not in model.cfg.proprio_keys
        else int(goal.meta["colour_bin"]), **({"runtime": "onnx"} if p.policy == "onnx" else {}),
        **({"world": world} if world != "kitchen" else {}),
        **({"rivals": {k: int(sum(v)) for k, v in rivals.items()}} if rivals else {})})


STAGE = STAGES.add(Stage("evaluate", 4, EvaluateParams, EVALUATION, run,
                         doc="seeded closed-loop rollouts per task: success, partial success, subtasks"))
