"""Tasks and their success detectors (predicates on the world's state).

``TASKS`` maps every evaluated task to a ``Task``; ``cook`` is the long-horizon composite
slide_pot -> put_object_in_pot -> put_lid_on_pot -> turn_knob, scored per subtask in order.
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


def _xy(p: np.ndarray) -> np.ndarray:
    return np.asarray(p[:2])


def reached_green_block(w) -> bool:
    b, t = w.pos("green_block"), w.tcp()
    return bool(np.linalg.norm(_xy(t) - _xy(b)) < 0.03 and t[2] - (b[2] + L.BLOCK_HALF_M) < 0.035)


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
}


@dataclass(frozen=True)
class Task:
    name: str
    subtasks: tuple[str, ...]  # one entry for a primitive task
    max_steps: int  # evaluation horizon at 5 Hz


TASKS: dict[str, Task] = {n: Task(n, (n,), 60) for n in PRIMITIVE_TASKS}
TASKS["cook"] = Task("cook", COOK_SUBTASKS, 220)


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
