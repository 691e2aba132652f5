"""Hand demonstrations: the same scene with the robot hidden and a skin-coloured hand doing the task.

The hand runs the same closed-loop primitives as the robot, but moves like a person: a random
overall speed (0.6x to 1.7x the robot's typical speed), low-passed (smooth starts and stops).
Between subtasks the person stops briefly (``pause_steps``, default ``PAUSE_STEPS``, labelled idle
like the robot's pauses in play) before reaching for the next object, as people do between
movement units; ``pause_steps = 0`` gives the older demos that flow on without a pause. Objects move physically (the hand is a kinematic body that
pushes them; a closed hand holds an object). The log carries images, the metadata ``task`` and
``n_subtasks``, and the ground truth: the hand point's pixels, labels and object states.
``world="affordances"`` (sim/worlds.py) starts the scene that world's way and allows its grouped
tasks; the scene metadata then says ``"world": "affordances"``.
"""
from __future__ import annotations

import numpy as np

from pipeline.errors import ConfigError
from schemas.contract import LogBundle
from sim.operator import Driver, Style
from sim.primitives import ALL_PRIMITIVES
from sim.record import Recorder
from sim.tasks import TASKS, Tracker, check_world_task

IDLE_STEPS = 2  # still frames at the start and the end
SUBTASK_MAX_STEPS = 60
PAUSE_STEPS = 2  # still frames between subtasks (0.4 s at 5 Hz): the person's own pause


def subtasks_for(task: str, n_subtasks: int | None) -> tuple[str, ...]:
    if task not in TASKS:
        raise ConfigError(f"unknown task {task!r}; tasks: {sorted(TASKS)}")
    subs = TASKS[task].subtasks
    n = len(subs) if n_subtasks is None else n_subtasks
    if not 1 <= n <= len(subs):
        raise ConfigError(f"--subtasks for {task} must be in [1, {len(subs)}], got {n}")
    return subs[:n]


def hand_demo(task: str, seed: int = 0, camera_shift_deg: float = 0.0, axis: str = "yaw", ood: bool = False,
              n_subtasks: int | None = None, image_size: int = 128,
              cameras: tuple[str, ...] | None = None, pause_steps: int = PAUSE_STEPS, world: str = "kitchen") -> LogBundle:
    from sim.cameras import CAMERAS
    from sim.scene import SceneOptions
    from sim.world import World

    subs = subtasks_for(task, n_subtasks)
    check_world_task(world, task)
    if axis not in ("yaw", "pitch"):
        raise ConfigError(f"axis must be yaw or pitch, got {axis!r}")
    rng = np.random.default_rng(seed)
    w = World(SceneOptions(False, ood, camera_shift_deg, axis, image_size, world), tuple(cameras or CAMERAS))
    w.reset(rng)
    tracker = Tracker(TASKS[task])
    w.on_chunk = tracker
    rec = Recorder(w, seed, robot=False)
    speed = 0.026 * float(rng.uniform(0.6, 1.7))
    driver = Driver(w, rng, Style(speed_m=speed, noise_m=0.0008, smooth=0.45, min_step_m=0.003))
    grip = -1.0
    for _ in range(IDLE_STEPS):
        rec.observe(None, -1)
        rec.act(driver.hold(grip))
    for k, name in enumerate(subs):
        for _ in range(pause_steps if k else 0):  # the person pauses before the next subtask
            rec.observe(None, -1)
            rec.act(driver.hold(grip))
        for i, (target, grip) in enumerate(ALL_PRIMITIVES[name](w, rng)):
            if i >= SUBTASK_MAX_STEPS:
                break
            rec.observe(name, k)
            rec.act(driver.action(target, grip))
    for _ in range(IDLE_STEPS):
        rec.observe(None, -1)
        rec.act(driver.hold(grip))
    # the world is in the scene metadata (ground truth) and, outside the kitchen, in the demo's own record:
    # evaluation rolls out in the world the demo was recorded in (pipeline/stages/evaluate.py)
    b = rec.bundle({"task": task, "n_subtasks": str(len(subs)), **({"world": world} if world != "kitchen" else {})})
    b.extra["success"] = dict(zip(subs, tracker.done))  # the subtasks performed; not written, for summaries
    return b
