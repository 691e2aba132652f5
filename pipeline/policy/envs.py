"""Evaluation environments by name. ``kitchen`` is the MuJoCo world in ``sim/``.

A factory takes (image_size, cameras) and returns an object with ``reset(task, seed) -> obs``,
``step(action) -> obs``, ``success()``, ``progress()`` and optionally ``subtask_success()``;
obs = {"frames": {camera: (H, W, 3) uint8}, "joint_pos_rad": (J,), "joint_vel_rad_s": (J,)}.
A factory that also takes ``world=`` (the kitchen's: sim/worlds.py) can start a world variant;
``make_env`` passes it only for a variant, so other factories keep their two arguments.
"""
from __future__ import annotations

from typing import Any, Callable

from pipeline.errors import StageError
from pipeline.registry import Registry

ENVS: Registry[Callable[..., Any]] = Registry("evaluation env")
DEFAULT_HORIZON = {"cook": 160}  # steps at 5 Hz, used when the task does not say
FALLBACK_HORIZON = 60


@ENVS.register("kitchen")
def kitchen(image_size: int, cameras: tuple[str, ...], world: str = "kitchen"):
    try:
        from sim.env import KitchenEnv
    except ImportError as e:
        raise StageError(f"the kitchen world (sim/) cannot be imported ({e}). Fix: install the project with "
                         "`make install`, or evaluate with another registered env") from None
    return KitchenEnv(image_size=image_size, cameras=tuple(cameras), world=world)


def make_env(name: str, image_size: int, cameras: tuple[str, ...], world: str = "kitchen"):
    """Env ``name`` in ``world`` (the demo's; "kitchen" = the env's own default, called as always)."""
    factory = ENVS.get(name)
    if world == "kitchen":
        return factory(image_size, cameras)
    try:
        import inspect

        takes_world = "world" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        takes_world = False
    if not takes_world:
        raise StageError(f"evaluate: the demo was recorded in the {world!r} world, and env {name!r} has no world "
                         "variants (its factory takes no world=). Fix: evaluate it with env = \"kitchen\" (the "
                         "simulator's worlds, sim/worlds.py), or record the demo in that env's own world")
    return factory(image_size, cameras, world=world)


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
