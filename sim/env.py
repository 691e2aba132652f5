"""Evaluation environment: ``KitchenEnv().reset(task, seed)``, ``step(action)``, ``success()``.

``KitchenEnv(world="affordances")`` evaluates the grouped tasks (sim/worlds.py, sim.tasks.WORLD_TASKS).

Observations are exactly what ingest yields from a play log: ``{"frames": {camera: (H, W, 3)
uint8}, "joint_pos_rad": (J,), "joint_vel_rad_s": (J,)}`` (the logs are JPEG-compressed; the
env's frames are not). Actions follow ``sim.ACTION_NAMES``. ``progress()`` is the fraction of
subtasks done (in order) and ``subtask_success()`` names them.
"""
from __future__ import annotations

import numpy as np

from pipeline.errors import ConfigError
from sim import ACTION_DIM, JOINT_NAMES
from sim.cameras import CAMERAS


class KitchenEnv:
    joint_names = JOINT_NAMES

    def __init__(self, image_size: int = 128, cameras: tuple[str, ...] = CAMERAS, ood: bool = False,
                 camera_shift_deg: float = 0.0, axis: str = "yaw", world: str = "kitchen", pot_colour: str = "grey"):
        from sim.scene import SceneOptions
        from sim.world import World

        bad = [c for c in cameras if c not in CAMERAS]
        if bad:
            raise ConfigError(f"unknown camera(s) {bad}; the kitchen has {list(CAMERAS)}")
        self.world = World(SceneOptions(True, ood, camera_shift_deg, axis, image_size, world, pot_colour), tuple(cameras))
        self.task: str | None = None
        self.tracker = None
        self.rival_trackers: dict = {}
        self.recorder = None
        self.t = 0

    def reset(self, task: str, seed: int, record: bool = False) -> dict:
        """Start an episode of ``task``; ``record=True`` keeps every step for ``rollout_bundle()``."""
        from sim.record import Recorder
        from sim.tasks import TASKS, Tracker, check_world_task, rival_tasks

        if task not in TASKS:
            raise ConfigError(f"unknown task {task!r}; tasks: {sorted(TASKS)}")
        check_world_task(self.world.opts.world, task)
        self.task = task
        self.world.reset(np.random.default_rng(seed))
        self.tracker = Tracker(TASKS[task])
        self.rival_trackers = {r: Tracker(TASKS[r]) for r in rival_tasks(self.world.opts.world, task)}
        self.world.on_chunk = self._check
        self._check(self.world)
        self.t = 0
        self.recorder = Recorder(self.world, seed, robot=True) if record else None
        self._closest = {"closest_xy_m": np.inf, "z_gap_m": np.nan}
        self._done_step = [-1] * len(self.tracker.done)  # the step each subtask was first done at (-1: not)
        self._track_closest()
        return self.obs()

    def _check(self, w) -> None:
        self.tracker(w)
        for t in self.rival_trackers.values():
            t(w)

    def _track_closest(self) -> None:
        """Scoring only: the tool centre's closest xy approach to the current subtask's target point,
        and its height above that point at that moment (sim.blind.target_point)."""
        from sim.blind import target_point

        subs = self.tracker.task.subtasks
        k = next((i for i, d in enumerate(self.tracker.done) if not d), len(subs) - 1)
        tcp, goal = self.world.tcp(), target_point(self.world, subs[k])
        dxy = float(np.linalg.norm(tcp[:2] - goal[:2]))
        if dxy < self._closest["closest_xy_m"]:
            self._closest = {"closest_xy_m": dxy, "z_gap_m": float(tcp[2] - goal[2])}

    def diagnostics(self) -> dict[str, float]:
        """Per-episode scoring diagnostics from sim state (never a policy input). A task of several
        subtasks adds ``done_step/<subtask>``: the step its detector fired at (-1: never), which the
        report sets beside the sequencer's switch steps."""
        subs = self.tracker.task.subtasks
        steps = {f"done_step/{n}": float(t) for n, t in zip(subs, self._done_step)} if len(subs) > 1 else {}
        return {**self._closest, **steps}

    def rivals(self) -> dict[str, bool]:
        """Scoring only: whether each of the task's group siblings (affordances world, ``sim.tasks.GROUPS``)
        was done instead, from the same start: the demo-swap confusion. Empty outside a group."""
        return {r: t.success() for r, t in self.rival_trackers.items()}

    def blind_actor(self, seed: int = 0):
        """Method ``blind``: the scripted expert aimed at each object region's centre (sim.blind)."""
        from sim.blind import BlindActor

        return BlindActor(self, seed)

    def step(self, action: np.ndarray) -> dict:
        a = np.asarray(action, float).reshape(-1)
        if a.shape != (ACTION_DIM,) or not np.all(np.isfinite(a)):
            raise ConfigError(f"action must be {ACTION_DIM} finite numbers (sim.ACTION_NAMES), got {a!r}")
        if self.recorder is not None:
            self.recorder.log_action(a)
        self.world.act(a[:3], float(a[3]))
        self.t += 1
        self._done_step = [self.t if d and t < 0 else t for d, t in zip(self.tracker.done, self._done_step)]
        self._track_closest()
        return self.obs()

    def obs(self) -> dict:
        q, v = self.world.effector.joints()
        frames = self.world.render()
        if self.recorder is not None and len(self.recorder) == self.t:
            subs = self.tracker.task.subtasks
            k = next((i for i, d in enumerate(self.tracker.done) if not d), len(subs) - 1)
            self.recorder.observe(subs[k], k, frames)
        # float32 like the ingest stage's episode arrays
        return {"frames": frames, "joint_pos_rad": q.astype(np.float32), "joint_vel_rad_s": v.astype(np.float32)}

    def rollout_bundle(self):
        """The recorded episode (``reset(..., record=True)``) as a ``LogBundle``: write it with
        ``pipeline.logs.write.write_mcap``, view it with ``viz.rollout.record_rollout``. The last
        observation has no action yet; it is dropped so every frame has the action taken there."""
        if self.recorder is None:
            raise ConfigError("nothing recorded: call reset(task, seed, record=True) first")
        rec = self.recorder
        n = len(rec.rows["a"])
        for k in list(rec.rows):
            del rec.rows[k][n:]
        for d in (rec.frames, rec.px, rec.vis):
            for c in d:
                del d[c][n:]
        b = rec.bundle()  # labels: sim task_id = the current subtask (sim.primitives.PLAY_LABELS)
        b.extra["success"] = self.subtask_success()
        self.recorder = None
        return b

    def success(self) -> bool:
        return self.tracker.success()

    def progress(self) -> float:
        return self.tracker.progress()

    def subtask_success(self) -> dict[str, bool]:
        return dict(zip(self.tracker.task.subtasks, self.tracker.done))

    def max_steps(self) -> int:
        from sim.tasks import TASKS

        return TASKS[self.task].max_steps
