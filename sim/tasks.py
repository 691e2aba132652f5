"""Tasks and their success detectors (predicates on the world's state).

``TASKS`` maps every evaluated task to a ``Task``; ``cook`` is the long-horizon composite
slide_pot -> put_object_in_pot -> put_lid_on_pot -> turn_knob, scored per subtask in order.
``GROUPS`` are the affordances world's task groups: one object, several behaviours, and each
behaviour's detector stays false while the group's other behaviours are performed.
``WORLD_TASKS`` says which tasks each world (sim/worlds.py) evaluates.
A ``Tracker`` checks the predicates after every physics chunk and keeps them once reached
(a pressed button springs back; it still counts).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from sim import layout as L

STANDARD_TASKS = ("reach_green_block", "press_button", "close_microwave")
COOK_SUBTASKS = ("slide_pot", "put_object_in_pot", "put_lid_on_pot", "turn_knob")
PRIMITIVE_TASKS = STANDARD_TASKS + COOK_SUBTASKS
GROUPS: dict[str, tuple[str, ...]] = {  # group -> its tasks, one shared object each (affordances world)
    "microwave_door": ("open_microwave", "close_microwave"),
    "green_block_push": ("push_green_block_left", "push_green_block_right"),
    "green_block_lift": ("tap_green_block", "pick_up_green_block"),
}
GROUPED_TASKS = tuple(t for g in GROUPS.values() for t in g)
DOOR_OPEN_RAD = 1.25  # about 72 degrees; the affordances world's door starts at 25-55
PUSH_M = 0.04  # a push counts once the block moved this far along x from where the task began
LIFT_Z_M = 0.08  # a pick counts once the held block's centre is this high (it rests at 0.02)


def _xy(p: np.ndarray) -> np.ndarray:
    return np.asarray(p[:2])


def reached_green_block(w) -> bool:
    b, t = w.pos("green_block"), w.tcp()
    return bool(np.linalg.norm(_xy(t) - _xy(b)) < 0.03 and t[2] - (b[2] + L.BLOCK_HALF_M) < 0.035)


def tapped_green_block(w) -> bool:
    """The closed gripper (or fist) touched the block from above and left it on the table: a reach
    that is not a pick (a pick opens the hand and then holds the block)."""
    b, t = w.pos("green_block"), w.tcp()
    dz = t[2] - (b[2] + L.BLOCK_HALF_M)
    return bool(np.linalg.norm(_xy(t) - _xy(b)) < 0.03 and -0.005 < dz < 0.035 and w.closed and w.held is None
                and b[2] < 0.03)


def picked_up_green_block(w) -> bool:
    return bool(w.held == "green_block" and w.pos("green_block")[2] > LIFT_Z_M)


def _pushed_x(w) -> float:
    """m: how far the green block moved along +x since the task began (``World.mark_task_start``)."""
    return float(w.pos("green_block")[0] - w.task_start["green_block"][0])


def pushed_green_block_left(w) -> bool:
    return bool(_pushed_x(w) < -PUSH_M and w.held is None and w.pos("green_block")[2] < 0.03)


def pushed_green_block_right(w) -> bool:
    return bool(_pushed_x(w) > PUSH_M and w.held is None and w.pos("green_block")[2] < 0.03)


def microwave_open(w) -> bool:
    return w.joint("microwave_door") > DOOR_OPEN_RAD


def button_pressed(w) -> bool:
    return w.joint("button") < -0.7 * L.BUTTON_TRAVEL_M


def microwave_closed(w) -> bool:
    return w.joint("microwave_door") < 0.09  # about 5 degrees


def pot_on_stove(w) -> bool:
    return bool(np.linalg.norm(_xy(w.pos("pot")) - np.asarray(L.STOVE_XY)) < 0.04)


def _in_pot(w, name: str) -> np.ndarray:
    """(3,) m: offset of body ``name`` from the pot's origin (its floor centre), in the pot's frame."""
    d = w.data
    pid = w.model.body("pot").id
    rot = d.xmat[pid].reshape(3, 3)
    return (w.pos(name) - d.xpos[pid]) @ rot


def object_in_pot(w) -> bool:
    off = _in_pot(w, "carrot")
    return bool(w.held != "carrot" and np.all(np.abs(off[:2]) < L.POT_HALF_M - 0.006) and off[2] < 0.05)


def lid_on_pot(w) -> bool:
    off = _in_pot(w, "lid")
    return bool(w.held != "lid" and np.linalg.norm(off[:2]) < 0.025 and 0.045 < off[2] < 0.08)


def knob_turned(w) -> bool:
    return w.joint("knob") > 1.0  # about 57 degrees


DETECTORS: dict[str, Callable] = {
    "reach_green_block": reached_green_block, "press_button": button_pressed,
    "close_microwave": microwave_closed, "slide_pot": pot_on_stove, "put_object_in_pot": object_in_pot,
    "put_lid_on_pot": lid_on_pot, "turn_knob": knob_turned,
    "open_microwave": microwave_open, "push_green_block_left": pushed_green_block_left,
    "push_green_block_right": pushed_green_block_right, "tap_green_block": tapped_green_block,
    "pick_up_green_block": picked_up_green_block,
}


@dataclass(frozen=True)
class Task:
    name: str
    subtasks: tuple[str, ...]  # one entry for a primitive task
    max_steps: int  # evaluation horizon at 5 Hz


TASKS: dict[str, Task] = {n: Task(n, (n,), 60) for n in PRIMITIVE_TASKS}
TASKS["cook"] = Task("cook", COOK_SUBTASKS, 220)
TASKS.update({n: Task(n, (n,), 60) for n in GROUPED_TASKS if n not in TASKS})
WORLD_TASKS: dict[str, tuple[str, ...]] = {
    "kitchen": PRIMITIVE_TASKS + ("cook",),
    # the grouped tasks first; the kitchen's tasks still work there (its play covers the grouped
    # behaviours, press_button, and reach_green_block through tap_green_block's motion)
    "affordances": GROUPED_TASKS + tuple(t for t in PRIMITIVE_TASKS + ("cook",) if t not in GROUPED_TASKS),
}


def check_world_task(world: str, task: str) -> None:
    from pipeline.errors import ConfigError
    from sim.worlds import world_spec

    world_spec(world)
    if task not in WORLD_TASKS[world]:
        raise ConfigError(f"task {task!r} is not evaluated in the {world} world; its tasks: {list(WORLD_TASKS[world])}. "
                          f"Fix: pick one of those, or the world whose tasks hold it ({[w for w, t in WORLD_TASKS.items() if task in t]})")


def rival_tasks(world: str, task: str) -> tuple[str, ...]:
    """The other tasks of ``task``'s group, scored alongside it in the affordances world (every task of a
    group starts from the same state there), so a rollout says which behaviour it did; none elsewhere."""
    if world != "affordances":
        return ()
    return next((tuple(t for t in g if t != task) for g in GROUPS.values() if task in g), ())


@dataclass
class Tracker:
    """Sticky, in-order subtask success for one episode of ``task``."""

    task: Task
    done: list[bool] = field(default_factory=list)

    def __post_init__(self):
        self.done = [False] * len(self.task.subtasks)

    def __call__(self, w) -> None:
        for i, name in enumerate(self.task.subtasks):
            if self.done[i]:
                continue
            if DETECTORS[name](w):
                self.done[i] = True
            break  # in order: a later subtask counts only after the earlier ones

    def success(self) -> bool:
        return all(self.done)

    def progress(self) -> float:
        return sum(self.done) / len(self.done)
