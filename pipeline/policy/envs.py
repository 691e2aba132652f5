"""Evaluation environments by name. ``kitchen`` is the MuJoCo world in ``sim/``.

A factory takes (image_size, cameras) and returns an object with ``reset(task, seed) -> obs``,
``step(action) -> obs``, ``success()``, ``progress()`` and optionally ``subtask_success()``;
obs = {"frames": {camera: (H, W, 3) uint8}, "joint_pos_rad": (J,), "joint_vel_rad_s": (J,)}.
"""
from __future__ import annotations

from typing import Any, Callable

from pipeline.errors import StageError
from pipeline.registry import Registry

ENVS: Registry[Callable[..., Any]] = Registry("evaluation env")
DEFAULT_HORIZON = {"cook": 160}  # steps at 5 Hz, used when the task does not say
FALLBACK_HORIZON = 60


@ENVS.register("kitchen")
def kitchen(image_size: int, cameras: tuple[str, ...]):
    try:
        from sim.env import KitchenEnv
    except ImportError as e:
        raise StageError(f"the kitchen world (sim/) cannot be imported ({e}). Fix: install the project with "
                         "`make install`, or evaluate with another registered env") from None
    return KitchenEnv(image_size=image_size, cameras=tuple(cameras))


def task_horizon(env_name: str, task: str) -> int:
    """The task's own horizon (``sim.tasks.TASKS[task].max_steps``) when it has one, else a default."""
    if env_name == "kitchen":
        try:
            from sim.tasks import TASKS
        except ImportError:
            return DEFAULT_HORIZON.get(task, FALLBACK_HORIZON)
        if task in TASKS:
            return int(TASKS[task].max_steps)
    return DEFAULT_HORIZON.get(task, FALLBACK_HORIZON)
