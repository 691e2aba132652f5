"""Would a target cue from pretraining on make the policy localise? (issue 11; dev seeds; an oracle)

The base policy averages over which block to go to (docs/findings/policy.md). This diagnostic
pretrains a base with one more proprio array, ``target_xyz`` (T, 3) m: for every play frame, the
point where the tool centre (forward kinematics of the logged joints) goes lowest in the primitive
that frame belongs to (hindsight; the primitives from the /sim ground truth; idle frames: the tool
centre itself). On the play data's green-block reaches that point lies within 2 mm of the block in
xy and 1.5-2 cm above its top. At evaluation the env adds the task's own
target point (``sim.blind.target_point``: the green block's top, the button) to every observation.
Both are oracle inputs, ground truth a method never sees: the question is only whether a base that
knows *where* to go then goes there. If it does, a target cue the pipeline can compute (the hand
demo's touched colour, located in the robot's views) is the lever to build; if not, it is not.

    .venv/bin/python experiments/oracle_goal.py --store .hand/store --config configs/benchmark.toml \
        --base oracle_goal_base.safetensors --trials 20   # the store `make benchmark` built

The colour target is now the pipeline's goal cue (stage ``goal``, ``pipeline/policy/goal.py``, on by
default); this script keeps the oracle and the variants that were measured against it.

The play data and pretraining settings come from ``--config`` (the benchmark's base, so the
control is the stored base); the rollouts use dev evaluation seeds (``--seed``, 10000 on), never
the benchmark's test seeds. ``--base`` caches the pretrained oracle base (an ``Artefact`` file).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

KEY = "target_xyz"  # the oracle proprio array, m
IMAGE_KEY = "target_px"  # the computed one: (x, y) / image size in the tracking camera (external)


def hindsight_targets(point_xyz: np.ndarray, primitive: np.ndarray) -> np.ndarray:
    """(T, 3) tool centre m, (T,) primitive index (-1 idle) -> (T, 3): per primitive run, the tool
    centre at its lowest frame; idle frames keep their own position."""
    out = point_xyz.astype(np.float32).copy()
    t, T = 0, len(primitive)
    while t < T:
        e = t
        while e < T and primitive[e] == primitive[t]:
            e += 1
        if primitive[t] >= 0:
            out[t:e] = point_xyz[t + int(np.argmin(point_xyz[t:e, 2]))]
        t = e
    return out


def image_targets(track_xy: np.ndarray, bounds: np.ndarray, tip_xy: np.ndarray, size: int) -> np.ndarray:
    """(T, 2) tracked point px, (S, 2) sub-trajectory [start, end), (S, 2) each one's tip point px at
    its contact frame -> (T, 2) in [0, 1]: per sub-trajectory its tip point, elsewhere the tracked point."""
    out = np.asarray(track_xy, np.float32).copy()
    for (a, b), xy in zip(np.asarray(bounds, int), tip_xy):
        out[a:b] = xy
    return out / np.float32(size)


def colour_targets(frames: np.ndarray, bounds: np.ndarray, hist: np.ndarray, fallback_px: np.ndarray,
                   tip_weight: float) -> np.ndarray:
    """(S, 2) px: per sub-trajectory the centroid of its tip colour's pixels (``touch.tip_colour``) in
    its first frame of ``frames``; ``fallback_px`` (S, 2) where the tip holds no colour or the frame none."""
    from pipeline.policy.goal import colour_centroid
    from pipeline.stages.touch import tip_colour

    out = np.asarray(fallback_px, np.float32).copy()
    size = frames.shape[2]
    for s, (a, _b) in enumerate(np.asarray(bounds, int)):
        b = tip_colour(hist[s], tip_weight)
        c = None if b is None else colour_centroid(frames[a], b)
        if c is not None:
            out[s] = c * size
    return out


def image_env_factory(colours: dict[str, int], camera: str, freeze: bool = False, second: str | None = None):
    """The kitchen, with ``target_px``: where the demo's tip colour (``colours[task]``) is in the
    current ``camera`` frame (its pixels' centroid; the last one found, or the image centre).
    ``freeze``: located once, in the episode's first frame, and kept (as pretraining's targets are
    constant over a sub-trajectory; later the effector covers the object and moves its centroid)."""
    from pipeline.policy.goal import colour_centroid
    from sim.env import KitchenEnv

    def make(image_size: int, cameras: tuple[str, ...]):
        class ColourTargetEnv(KitchenEnv):
            def reset(self, task, seed, record=False):
                self._last, self._found = np.array([0.5, 0.5], np.float32), False
                return KitchenEnv.reset(self, task, seed, record)

            def obs(self) -> dict:
                o = super().obs()
                if not (freeze and self._found):
                    c = colour_centroid(np.asarray(o["frames"][camera]), colours[self.task])
                    self._last, self._found = (self._last, self._found) if c is None else (c, True)
                    if second is not None:
                        c2 = colour_centroid(np.asarray(o["frames"][second]), colours[self.task])
                        self._second = np.float32([0.5, 0.5]) if c2 is None else c2
                o[IMAGE_KEY] = self._last if second is None else np.concatenate([self._last, self._second])
                return o

        return ColourTargetEnv(image_size=image_size, cameras=tuple(cameras))

    return make


def demo_colours(config: str, store_url: str, tasks: list[str]) -> dict[str, int]:
    """task -> the colour bin of the first standard demo's tip window (stage touch), from a store
    that has the (dev) hand demos: what the pipeline can read from a hand video."""
    from pipeline.project import load_project
    from pipeline.retrieval.scoring import condition, demo_name
    from pipeline.runner import status
    from pipeline.stages.touch import split
    from schemas.artefact import Artefact
    from stores import open_store

    st = open_store(store_url)
    plan = status(st, load_project(config), ["touch", "groundtruth"])
    out = {}
    for lg in sorted(plan.logs.get("demo", []), key=lambda lg: lg.log_id):
        gt = Artefact.from_bytes(st.get(plan.out["groundtruth"][lg.log_id].output))
        task = demo_name(gt)
        if task in tasks and task not in out and condition(gt)[0] == "standard":
            h = Artefact.from_bytes(st.get(plan.out["touch"][lg.log_id].output)).arrays["hist"][0]
            out[task] = int(np.argmax(split(h)[1]))  # the tip window's strongest bin
    missing = sorted(set(tasks) - set(out))
    if missing:
        raise SystemExit(f"no standard demo with a touch artefact for {missing} in {store_url} ({config})")
    return out


def oracle_env(image_size: int, cameras: tuple[str, ...]):
    """The kitchen, with the task's target point (sim.blind.target_point) in every observation."""
    from sim.blind import target_point
    from sim.env import KitchenEnv

    class TargetEnv(KitchenEnv):
        def obs(self) -> dict:
            o = super().obs()
            o[KEY] = target_point(self.world, self.task).astype(np.float32)
            return o

    return TargetEnv(image_size=image_size, cameras=tuple(cameras))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/benchmark.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--base", required=True, help="file caching the oracle base (written if absent)")
    ap.add_argument("--tasks", nargs="*", default=["reach_green_block", "press_button", "close_microwave"])
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=10_000, help="first evaluation seed (dev range)")
    ap.add_argument("--control", action="store_true", help="also roll out the stored base on the same seeds")
    ap.add_argument("--steps", type=int, default=0, help="pretraining steps (0: the config's; small for a smoke run)")
    ap.add_argument("--target", choices=("oracle", "image", "colour"), default="oracle",
                    help="oracle: target_xyz from ground truth; image: target_px, computed as the pipeline could "
                         "(play: each sub-trajectory's tip point); colour: the same, but the play target is the "
                         "centroid of the tip colour's pixels in the sub-trajectory's first frame, as at evaluation")
    ap.add_argument("--demo-config", default="configs/dev.toml", help="image: the hand demos' config ...")
    ap.add_argument("--demo-store", default=".hand/store", help="... and store (dev demos: their tip colours)")
    ap.add_argument("--freeze", action="store_true", help="image: locate the target in the first frame only")
    ap.add_argument("--two-views", action="store_true",
                    help="colour: also the tip colour's centroid in the over_shoulder view (target_px is 4-d)")
    ap.add_argument("--max-seconds", type=float, default=0.0, help="pretraining guard (0: the config's)")
    a = ap.parse_args()

    from pipeline.config import build
    from pipeline.policy.envs import ENVS
    from pipeline.policy.kinematics import derived
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages import evaluate, pretrain
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from stores import open_store

    cfg, st = load_project(a.config), open_store(a.store)
    plan = status(st, cfg, ["ingest", "groundtruth", "pretrain", "touch", "paths", "track"])
    get = lambda node, lid: Artefact.from_bytes(st.get(plan.out[node][lid].output))  # noqa: E731
    key = KEY if a.target == "oracle" else IMAGE_KEY
    if a.target != "oracle":
        a.freeze = a.freeze or a.target == "colour"  # its play targets come from first frames too
    if a.target == "oracle":
        env_name = "kitchen_oracle_target"
        if env_name not in ENVS:
            ENVS.register(env_name)(oracle_env)
    else:
        from pipeline.stages.touch import TouchParams

        colours = demo_colours(a.demo_config, a.demo_store, a.tasks)
        print(f"demo tip colour bins: {colours}", file=sys.stderr, flush=True)
        env_name = "kitchen_colour_target"
        if env_name not in ENVS:
            ENVS.register(env_name)(image_env_factory(colours, "external", a.freeze,
                                                      "over_shoulder" if a.two_views else None))
    base_path = Path(a.base)
    if base_path.exists():
        base = Artefact.from_bytes(base_path.read_bytes())
    else:
        eps = {}
        for lg in plan.logs["play"]:
            ep, gt = get("ingest", lg.log_id), get("groundtruth", lg.log_id)
            if a.target == "oracle":
                prim = np.rint(np.asarray(gt.arrays["primitive_index"], float).reshape(-1)).astype(int)
                tgt = hindsight_targets(derived(ep.arrays, "ee_pos_m").astype(float), prim)  # the tool centre, FK
            else:  # no ground truth: the touch stage's contact point, moved to the tip, per sub-trajectory
                tc, tr = get("touch", lg.log_id), get("track", lg.log_id)
                if tc.meta.get("camera") != "external":
                    raise SystemExit(f"{lg.log_id[:12]}: touch ran on camera {tc.meta.get('camera')}, not external")
                size = ep.arrays["frames/external"].shape[2]
                tip = tc.arrays["xy_px"] + np.float32(TouchParams().play_tip_offset_px) * size / 128.0
                bounds = get("paths", lg.log_id).arrays["bounds"]
                if a.target == "colour":
                    tip = colour_targets(ep.arrays["frames/external"], bounds, tc.arrays["hist"], tip,
                                         float(tc.meta["tip_weight"]))
                tgt = image_targets(tr.arrays["xy_px"], bounds, tip, size)
                if a.two_views:  # the same colour's centroid in the second view (else the image centre)
                    side = ep.arrays["frames/over_shoulder"].shape[2]
                    centre = np.full((len(bounds), 2), side / 2, np.float32)
                    second = colour_targets(ep.arrays["frames/over_shoulder"], bounds, tc.arrays["hist"], centre,
                                            float(tc.meta["tip_weight"]))
                    tgt = np.concatenate([tgt, image_targets(np.full((len(tgt), 2), side / 2), bounds, second,
                                                             side)], 1)
            if len(tgt) != len(ep.arrays["action"]):
                raise SystemExit(f"{lg.log_id[:12]}: ground truth has {len(tgt)} rows, the episode "
                                 f"{len(ep.arrays['action'])} frames")
            eps[lg.log_id] = Artefact(ep.schema, ep.version, {**ep.arrays, key: tgt}, ep.meta)
        pp = build(pretrain.PretrainParams, cfg.stage_params("pretrain"), "stages.pretrain")
        over = {"proprio": [*pp.proprio, key], "goal": "none",  # its own target array, not the stage's **({"steps": a.steps} if a.steps else {}),
                **({"max_seconds": a.max_seconds} if a.max_seconds else {})}
        pp = build(pretrain.PretrainParams, {**cfg.stage_params("pretrain"), **over}, "stages.pretrain")
        t0 = time.perf_counter()
        base = pretrain.run(pp, {"episodes": eps})
        print(f"pretrained the {a.target}-target base on {len(eps)} play logs in {time.perf_counter() - t0:.0f} s",
              file=sys.stderr, flush=True)
        base_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = base_path.with_suffix(".tmp")
        tmp.write_bytes(base.to_bytes())
        tmp.replace(base_path)
    stored = Artefact.from_bytes(st.get(plan.out["pretrain"][DATASET].output)) if a.control else None
    for task in a.tasks:
        demo = Artefact("demo_task", 1, {}, {"task": task})
        runs = [(f"{a.target} target" + (", two views" if a.two_views else "") + (", frozen" if a.freeze else ""),
                 env_name, base)] + ([("stored base", "kitchen", stored)] if stored else [])
        for name, env, b in runs:
            p = evaluate.EvaluateParams(policy="base", env=env, trials=a.trials, seed=a.seed, record_trials=0)
            ev = evaluate.run(p, {"demo": demo, "base": b})
            n, k = int(ev.meta["trials"]), int(ev.meta["successes"])
            lo, hi = wilson(k, n)
            xy = ev.arrays.get("diag/closest_xy_m")
            print(json.dumps({"task": task, "policy": name, "successes": k, "trials": n,
                              "ci95": [round(lo, 3), round(hi, 3)], "seeds": ev.meta["seeds"],
                              "mean_closest_xy_cm": None if xy is None else round(float(np.mean(xy)) * 100, 2)}),
                  flush=True)


if __name__ == "__main__":
    main()
