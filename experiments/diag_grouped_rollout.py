"""Where a grouped-task rollout goes: the tool centre relative to the green block (or, for the
microwave door's tasks, the door's angle and the handle), step by step.

Fine-tunes one arm of experiments/affordances_adapter.py (ARMS) on the dev demo of ``--task``, rolls
out dev trial seeds with HAND's voted cue (as evaluate does), and prints per trial, every ``--every``
steps, the tool centre's offset from the block (dx, dy, dz cm; x is the push axis), whether the
gripper is shut, and the block's displacement along x since the start (cm). The scripted expert's
path from the same starts is printed first as the reference (what play's primitive does). For
open_microwave and close_microwave each step shows the door's angle (deg), the tool centre's distance
to the handle (cm), the gripper (s shut, o open) and H while the door is held, and each trial ends with
a summary: the steps the door was held, the widest and the narrowest angle, and where the gripper first
shut: the door's angle and the tool centre's angle about the hinge (deg); per arm, the slope of that
angle on the door's starting angle (1: it grasps where the handle is; 0: at one place). Sim state is read here for
diagnosis only.

    MUJOCO_GL=egl .venv/bin/python experiments/diag_grouped_rollout.py --task push_green_block_left \
        [--arm oracle] [--trials 3] [--every 4] [--cue-bin 12]
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    from experiments._dev_store import dev_parser

    ap = dev_parser(__doc__, "configs/affordances.toml")
    ap.add_argument("--task", default="push_green_block_left")
    ap.add_argument("--arm", default="oracle")
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--cue-bin", type=int, default=None, help="locate this colour bin instead of the voted one")
    a = ap.parse_args()

    import numpy as np
    import torch

    from affordances_adapter import ARMS, TARGETS, Arms
    from pipeline.config import build
    from pipeline.policy.io import load_policy
    from pipeline.policy.observation import observation
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.project import load_project
    from pipeline.runner import run
    from pipeline.stages import evaluate
    from schemas.artefact import Artefact
    from sim.env import KitchenEnv
    from sim.operator import Expert
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false", *a.set])
    st = open_store(a.store)
    plan = run(st, cfg, [ARMS[a.arm][0] or "retrieve.hand"] + TARGETS, echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    arms = Arms(cfg, plan, get)
    base = arms.base
    lg = next(lg for lg in plan.logs["demo"] if get(plan.out["ingest"][lg.log_id].output).meta["task"] == a.task)
    goal = get(plan.out["goal_vote.hand"][lg.log_id].output)
    if a.cue_bin is not None:
        goal = Artefact(goal.schema, goal.version, goal.arrays, {**goal.meta, "colour_bin": a.cue_bin})
    adapter = arms.adapter(a.arm, lg.log_id)
    ep = build(evaluate.EvaluateParams, cfg.stage_params("evaluate"), "stages.evaluate")
    model, norm = load_policy(base, adapter)
    torch.manual_seed(ep.seed)
    torch.set_num_threads(1)
    raw = KitchenEnv(image_size=ep.image_size, cameras=model.cfg.cameras, world="affordances")
    env = evaluate.goal_env(raw, base, goal)
    act = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first, ep.ensemble_gripper)

    door = a.task in ("open_microwave", "close_microwave")

    def line(w, x0) -> str:
        if door:
            h = np.linalg.norm(w.tcp() - w.grasp_point("microwave_door")) * 100
            return f"{np.degrees(w.joint('microwave_door')):3.0f}deg h{h:4.1f}{'s' if w.closed else 'o'}{'H' if w.held == 'microwave_door' else ''}"
        tcp, blk = w.tcp(), w.pos("green_block")
        d = (tcp - blk) * 100
        return f"({d[0]:+5.1f},{d[1]:+5.1f},{d[2]:+5.1f}){'s' if w.closed else 'o'} bx{(blk[0] - x0) * 100:+4.1f}"

    aims = {"expert": [], a.arm: []}  # door tasks: (opened, start deg, door deg, tcp deg about the hinge) at the first shut
    for i in range(a.trials):
        seed = ep.seed + i
        for who in ("expert", a.arm):
            obs = env.reset(a.task, seed)
            x0 = raw.world.pos("green_block")[0]
            ex = Expert(raw, seed) if who == "expert" else None
            act.reset()
            trace, held, angles, aim = [], [], [], None
            for t in range(ep.horizon or raw.max_steps()):
                if t % a.every == 0:
                    trace.append(f"{t}:{line(raw.world, x0)}")
                was_shut = raw.world.closed
                obs = env.step(ex.act() if ex else act(observation(obs)))
                if door and aim is None and raw.world.closed and not was_shut:
                    aim = (np.degrees(raw.world.joint("microwave_door")), _hinge_deg(raw.world.tcp()))
                if door:
                    angles.append(np.degrees(raw.world.joint("microwave_door")))
                    if raw.world.held == "microwave_door":
                        held.append(t)
                if env.success() or (ex and ex.done):
                    break
            trace.append(f"{t + 1}:{line(raw.world, x0)}")
            summary = (f"  | held {f'{held[0]}-{held[-1]} ({len(held)} steps)' if held else 'never'}, "
                       f"widest {max(angles):.0f}deg, narrowest {min(angles):.0f}deg"
                       + (f", first close at door {aim[0]:.0f}deg with the tcp at {aim[1]:.0f}deg about the hinge" if aim else "")
                       ) if door else ""
            print(f"seed {seed} {who:8s} {'OK ' if env.success() else 'no '} cue {np.round(obs['target_px'], 3)}  "
                  + "  ".join(trace) + summary, flush=True)
            if aim:
                aims[who].append((env.success(), angles[0], *aim))
    for who, r in aims.items():
        if len(r) > 1:
            print(_aim_summary(who, np.asarray(r, float)))


def _aim_summary(who: str, r) -> str:
    """Where an arm first shuts its gripper on the door, against where the door started: rows of
    (opened, start deg, door deg, tcp deg about the hinge). The expert's slope is 1: it grasps where
    the handle is."""
    import numpy as np

    return (f"# {who}: {int(r[:, 0].sum())}/{len(r)} succeeded; at the first shut the tcp is {r[:, 3].mean():.0f} +- "
            f"{r[:, 3].std():.0f} deg about the hinge (door started {r[:, 1].min():.0f}-{r[:, 1].max():.0f}); slope of that "
            f"angle on the start angle {np.polyfit(r[:, 1], r[:, 3], 1)[0]:.2f}; tcp minus door {np.mean(r[:, 3] - r[:, 2]):.0f} "
            f"+- {np.std(r[:, 3] - r[:, 2]):.0f} deg")


def _hinge_deg(tcp) -> float:
    """The tool centre's angle about the door's hinge (deg), as the door's: 0 along the shut door."""
    import numpy as np

    from sim import layout as L
    v = np.asarray(tcp[:2]) - np.asarray(L.DOOR_HINGE_XY)
    return float(np.degrees(np.arctan2(-v[1], -v[0])))


if __name__ == "__main__":
    main()
