"""Can the policy go on from where the previous cook subtask ends? (issue 27, deliverable 1; dev seeds)

cook fails after its first subtask even with a perfect sequencer (experiments/oracle_cook.py): after
the slide the gripper stays shut and no pick starts. This harness separates that transition from
the policy's own skill at the previous subtask. For each later subtask k (put_object_in_pot,
put_lid_on_pot, turn_knob) and each trial seed it starts the policy from two states:

- ``reset``: the subtask on its own from the reset (gripper open, arm at home);
- ``handover``: a cook episode whose first k subtasks the scripted operator (sim/primitives.py)
  performs, ending as its primitive does (after the retreat, the gripper as that primitive left it:
  shut after a push); the policy takes over there.
- ``handover_open`` (``--starts``): as ``handover``, then the operator opens the gripper where the
  arm is (``OPEN_STEPS`` still steps): is it the shut fingers?
- ``handover_home``: as ``handover``, then the operator opens the gripper and drives the tool centre
  back to the reset's home point (``sim.world.HOME_TCP``, up to ``HOME_STEPS`` steps) and pauses: the
  arm is where a reset puts it and only the scene is the previous subtask's (the pot on the stove).

Either way the goal cue is play's own rule for subtask k (``oracle_cook.PLAY_BINS``: the piece of
the subtask's play colour nearest the projected target point, located in the frame where the policy
takes over), so the cue is the same oracle in both. Success: subtask k's detector within
``--horizon`` steps (60, a primitive's budget). Also counted: trials whose gripper command opened
(a[3] < 0) in the first 10 steps, and trials in which the subtask's object (the carrot, the lid) was
held at some step (``grasped``: the pick happened, whatever became of the place), and the median over
trials of the tool centre's closest xy approach to the subtask's target point (``sim.blind.target_point``:
the carrot's or the lid's grasp point, the knob), cm. Where a pick was made and the place missed, the
object's final distance from the pot and from the centre of the pot's reset region, cm (medians): does
the arm carry it to where the pot is, or to where a reset puts it? The scripted prefix reads the
simulator (it is the operator); the policy sees observations only.

    MUJOCO_GL=egl .venv/bin/python experiments/cook_transitions.py --config configs/dev_cook_3000.toml \\
        [--store .hand/store] [--trials 10] [--policies base hand]

``--place-cue`` (docs/findings/cook.md, section 1c): at the policy's first gripper close after an open
command in a pick-and-place subtask, the cue moves to the place, as play's ``[stages.goal] place =
"release"`` rule puts it once an object is held. The switch reads only the policy's own command.
``oracle`` (the default) puts it where the primitive would open the gripper over the pot (the tracked
point there, plus the touch stage's play tip offset), projected in the frame of that step: ground
truth. ``demo`` takes no ground truth: the tip point where the dev cook hand demo's sub-trajectory
for the subtask ends (its last tracked point plus the hand tip offset; the stove does not move, the
camera neither), one cell per demo.

The last line is a JSON summary (experiments/cook_transitions.out).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from sim import layout as L  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _dev_store import dev_parser, open_dev  # noqa: E402

OPEN_WITHIN = 10  # steps: did the gripper command open this early?
OPEN_STEPS = 3  # handover_open: still steps with the gripper opening
HOME_STEPS = 25  # handover_home: the most steps the operator takes back to the home point
STARTS = ("reset", "handover", "handover_open", "handover_home")
HELD = {"put_object_in_pot": "carrot", "put_lid_on_pot": "lid"}  # a pick-and-place's object: counted when held
COUNTER_POT_XY = np.mean(L.REGIONS["pot"], axis=1)  # (2,) m: the centre of the pot's reset region


def _median_cm(metres: list[float]) -> float | None:
    return round(float(np.median(metres)) * 100, 1) if metres else None


class Handover:
    """A cook env whose first ``k`` subtasks the scripted operator does at reset (``start`` =
    "handover"), or subtask ``k`` alone from the reset (``start`` = "reset"); the cue is play's rule
    for subtask k, located when the policy takes over. Scoring: subtask k's detector."""

    def __init__(self, env, k: int, start: str, camera: str = "external", place_cue: bool = False,
                 place_point=None):
        self.env, self.k, self.start, self.camera, self.place_cue = env, k, start, camera, place_cue
        self.place_point = None if place_point is None else np.asarray(place_point, np.float32)  # (2,) or oracle
        self.prefix_ok = True
        self.target = None

    def _project(self, xyz) -> np.ndarray:
        from sim.cameras import CAMERA_SPECS, project

        w = self.env.world
        cid = w.model.camera(self.camera).id
        px, _ = project(w.data.cam_xpos[cid], w.data.cam_xmat[cid].reshape(3, 3), CAMERA_SPECS[self.camera].fovy_deg,
                        w.size, w.size, np.asarray(xyz, float)[None])
        return np.clip(px[0] / w.size, 0, 1).astype(np.float32)

    def _place(self) -> np.ndarray:
        if self.place_point is not None:
            return self.place_point.copy()
        return self._oracle_place()

    def _oracle_place(self) -> np.ndarray:
        """Play's place cue (``[stages.goal] place = "release"``) for this subtask, as an oracle: the tracked
        point where the primitive opens the gripper over the pot, plus the play tip offset, (x, y) / size."""
        from pipeline.stages.touch import TouchParams
        from sim.primitives import release_z

        w = self.env.world
        release = np.array([*w.pos("pot")[:2], release_z(w, self.name)])
        pt = self._project(w.tracked_point() + (release - w.tcp()))  # the same gripper pose, moved there
        return (pt + np.float32(TouchParams().play_tip_offset_px) / 128.0).astype(np.float32)

    def _cue(self, obs, name):
        from experiments.oracle_cook import PLAY_BINS
        from pipeline.policy.goal import colour_centroid
        from sim.blind import target_point

        pt = self._project(target_point(self.env.world, name))
        frame = np.asarray(obs["frames"][self.camera])
        found = [c for b in PLAY_BINS[name] if (c := colour_centroid(frame, b, pt)) is not None]
        return min(found, key=lambda c: float(np.hypot(*(c - pt)))) if found else pt

    def reset(self, task, seed):
        from sim.operator import Driver, Style
        from sim.primitives import ALL_PRIMITIVES
        from sim.tasks import COOK_SUBTASKS

        self.name = COOK_SUBTASKS[self.k]
        if self.start == "reset":
            obs = self.env.reset(self.name, seed)
        else:
            obs = self.env.reset("cook", seed)
            rng = np.random.default_rng(seed)
            drv = Driver(self.env.world, rng, Style())
            for name in COOK_SUBTASKS[:self.k]:
                for i, (target, grip) in enumerate(ALL_PRIMITIVES[name](self.env.world, rng)):
                    if i >= 80:
                        break
                    obs = self.env.step(drv.action(target, grip))
            self.prefix_ok = all(self.env.tracker.done[:self.k])
            if self.start == "handover_home":
                from sim.world import HOME_TCP
                for _ in range(HOME_STEPS):
                    if np.linalg.norm(self.env.world.tcp() - HOME_TCP) < 0.01:
                        break
                    obs = self.env.step(drv.action(HOME_TCP, -1.0))
            if self.start in ("handover_open", "handover_home"):
                for _ in range(OPEN_STEPS):
                    obs = self.env.step(drv.hold(-1.0))
            self.t0 = self.env.t
        self.target = self._cue(obs, self.name)
        self.grasped, self.closest_m, self.object_end = False, np.inf, None
        self.opened_cmd, self.switched = False, False
        return self._with(obs)

    def _with(self, obs):
        from pipeline.policy.goal import GOAL_KEY
        return {**obs, GOAL_KEY: self.target.copy()}

    def step(self, a):
        from sim.blind import target_point

        if self.place_cue and self.name in HELD and not self.switched:  # the policy's own command only
            if a[3] > 0 and self.opened_cmd:
                self.target, self.switched = self._place(), True
            self.opened_cmd = self.opened_cmd or a[3] < 0
        obs = self.env.step(a)
        w = self.env.world
        self.grasped = self.grasped or (self.name in HELD and w.held == HELD[self.name])
        self.closest_m = min(self.closest_m, float(np.linalg.norm(w.tcp()[:2] - target_point(w, self.name)[:2])))
        if self.name in HELD:  # where the object is now: from the pot, and from where a reset puts the pot
            xy = w.pos(HELD[self.name])[:2]
            self.object_end = (float(np.linalg.norm(xy - w.pos("pot")[:2])), float(np.linalg.norm(xy - COUNTER_POT_XY)))
        return self._with(obs)

    def success(self) -> bool:
        return self.env.success() if self.start == "reset" else bool(self.env.tracker.done[self.k])

    def progress(self) -> float:
        return float(self.success())


def demo_places(d, size: int) -> list[tuple[str, dict[int, np.ndarray]]]:
    """Per dev cook hand demo: {subtask index: (2,) (x, y) / size, the tip point where its sub-trajectory
    for that subtask ends} (its last tracked point plus the touch stage's hand tip offset). A demo cut into
    another number of sub-trajectories than cook has subtasks is left out, with a line saying so."""
    from pipeline.policy.goal import tip_points
    from pipeline.retrieval.index import paths_arrays
    from pipeline.stages.touch import TouchParams
    from sim.tasks import COOK_SUBTASKS

    tracks, paths = d.outputs("track"), d.outputs("paths")
    off = tuple(TouchParams().hand_tip_offset_px)
    out = []
    for lg in d.plan.logs["demo"]:
        bounds = np.asarray(paths_arrays(paths[lg.log_id], "cook_transitions")[2], int)
        if len(bounds) != len(COOK_SUBTASKS):
            print(f"# {lg.path.name}: {len(bounds)} sub-trajectories, cook has {len(COOK_SUBTASKS)}: left out", flush=True)
            continue
        xy = np.asarray(tracks[lg.log_id].arrays["xy_px"], np.float32)
        out.append((lg.path.stem, {k: tip_points(xy[int(b) - 1][None], off, size)[0] for k, (_, b) in enumerate(bounds)}))
    return out


def main() -> None:
    ap = dev_parser(__doc__, "configs/dev_cook_3000.toml")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--horizon", type=int, default=60)
    ap.add_argument("--policies", nargs="+", default=["base", "hand"], help="base: the pretrained policy with the "
                    "oracle cue; hand: each dev cook demo's HAND adapter with it")
    ap.add_argument("--subtasks", nargs="+", type=int, default=[1, 2, 3], help="cook subtask indices to start")
    ap.add_argument("--starts", nargs="+", default=["reset", "handover"], choices=STARTS,
                    help="where the policy takes over (see the module doc)")
    ap.add_argument("--trace", action="store_true", help="print each handover trial's gripper commands (+ shut, "
                    "- open) and the tool centre's height, cm, every 5 steps")
    ap.add_argument("--place-cue", nargs="?", const="oracle", choices=("oracle", "demo"), default=None,
                    help="move the cue to the place at the policy's first grasp: oracle (the default), from the "
                    "simulator; demo, where each dev cook hand demo's sub-trajectory for the subtask ends")
    a = ap.parse_args()

    import torch

    from sim.env import KitchenEnv
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner, rollout
    from pipeline.policy.train import torch_threads
    from pipeline.runner import DATASET
    from sim.tasks import COOK_SUBTASKS

    d = open_dev(a.config, a.store, a.set, (["finetune.hand"] if "hand" in a.policies else [])
                 + (["track", "paths"] if a.place_cue == "demo" else []))
    base, ep = d.base, d.ep
    adapters = list(d.outputs("finetune.hand").values())
    if ep.env != "kitchen":
        raise SystemExit(f"--config evaluates in env {ep.env!r}: this harness drives the kitchen's scripted operator")
    print(f"# config {a.config}  base {d.plan.out['pretrain'][DATASET].output[:12]}  "
          f"({base.meta.get('train', {}).get('steps')} steps)  cook adapters {len(adapters)}  "
          f"trial seeds {ep.seed}..{ep.seed + a.trials - 1}  horizon {a.horizon}", flush=True)
    cells = {"base": [None]} if "base" in a.policies else {}
    if "hand" in a.policies:
        cells["hand"] = adapters
    places = demo_places(d, ep.image_size) if a.place_cue == "demo" else [(a.place_cue, None)]
    pot_colour = str(d.cfg.sim.get("pot_colour", "grey"))  # the play's pot ([sim] pot_colour)
    summary: dict = {}
    with torch_threads(1):
        for pol, ads in cells.items():
            for adapter in ads:
                model, norm = load_policy(base, adapter)
                for place_from, points in places:
                    for k in a.subtasks:
                        for start in a.starts:
                            torch.manual_seed(ep.seed)
                            runner = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first,
                                                 ep.ensemble_gripper)
                            kitchen = KitchenEnv(ep.image_size, model.cfg.cameras, pot_colour=pot_colour)
                            env = Handover(kitchen, k, start, place_cue=bool(a.place_cue),
                                           place_point=None if points is None else points[k])
                            ok, opened, valid, grasped, closest, dropped, switched = 0, 0, 0, 0, [], [], 0
                            for i in range(a.trials):
                                r = rollout(env, runner, "cook", ep.seed + i, a.horizon)
                                if not env.prefix_ok:
                                    continue  # the scripted prefix itself failed: no handover state
                                valid += 1
                                ok += int(r.success)
                                grasped += int(env.grasped)
                                switched += int(env.switched)
                                closest.append(env.closest_m)
                                if env.grasped and not r.success and env.object_end is not None:
                                    dropped.append(env.object_end)
                                opened += int(bool((r.actions[:OPEN_WITHIN, 3] < 0).any()))
                                if a.trace and start != "reset":
                                    print(f"#   {COOK_SUBTASKS[k]} {ep.seed + i}: grip "
                                          + "".join("+" if g > 0 else "-" for g in r.actions[:, 3])
                                          + f"  dz {np.round(np.cumsum(r.actions[:, 2])[::5] * 100, 1).tolist()}", flush=True)
                            env.env.close() if hasattr(env.env, "close") else None
                            row = {"policy": pol, "adapter": None if adapter is None else adapter.meta.get("demo_log", "")[:8],
                                   "subtask": COOK_SUBTASKS[k], "start": start, "trials": valid, "success": ok,
                                   "opened_in_10": opened, "grasped": grasped,
                                   **({"place_cue": place_from, "place_cue_switched": switched} if a.place_cue else {}),
                                   "closest_cm_median": _median_cm(closest),
                                   "missed_place_cm_from_pot_median": _median_cm([d[0] for d in dropped]),
                                   "missed_place_cm_from_counter_pot_median": _median_cm([d[1] for d in dropped])}
                            print(json.dumps(row), flush=True)
                            c = summary.setdefault(f"{pol}/{COOK_SUBTASKS[k]}/{start}" + (f"/{place_from}" if a.place_cue else ""), {"trials": 0, "success": 0, "opened_in_10": 0, "grasped": 0})
                            for f in c:
                                c[f] += row[f]
    print(json.dumps({"summary": summary}))


if __name__ == "__main__":
    main()
