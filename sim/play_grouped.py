"""The affordances world's play mix: every behaviour of a group about equally, on the same objects.

``choose_grouped(w, rng, done)`` picks the next primitive of a play episode (``sim.play`` runs
it): a feasible behaviour of the groups in ``sim.tasks.GROUPS`` (weight 1 each, times
``REPEAT_FACTOR`` for every time it was done this episode, so an episode spreads over the
behaviours), ``press_button`` (the standard task on its own object) and ``wander`` less often.
A pick is always followed by ``place_green_block`` (not evaluated), which sets the block down
elsewhere in its region, so the next behaviours start from another state. The door alternates by
itself: it opens from closed or part-open and closes from part-open or open.
"""
from __future__ import annotations

import numpy as np

from sim.play import REPEAT_FACTOR
from sim.tasks import GROUPED_TASKS

WEIGHTS = {"press_button": 0.5, "wander": 0.3}  # the group behaviours weigh 1.0
LANE_X_M = (-0.03, 0.07)  # a push starts only inside this x range, so the block stays on its lane
LANE_Y_M = (0.42, 0.53)


def _green_free(w) -> bool:
    p = w.pos("green_block")
    return bool(w.held is None and p[2] < 0.03 and LANE_Y_M[0] < p[1] < LANE_Y_M[1] and -0.12 < p[0] < 0.16)


def feasible(w, name: str) -> bool:
    door = w.joint("microwave_door")
    x = w.pos("green_block")[0]
    return {
        "open_microwave": door < 1.0,
        "close_microwave": door > 0.35,
        "push_green_block_left": _green_free(w) and x > LANE_X_M[0],
        "push_green_block_right": _green_free(w) and x < LANE_X_M[1],
        "tap_green_block": _green_free(w),
        "pick_up_green_block": _green_free(w),
        "press_button": True, "wander": True,
    }[name]


def choose_grouped(w, rng: np.random.Generator, done: list[str]) -> str:
    if w.held == "green_block":
        return "place_green_block"
    names = [n for n in (*GROUPED_TASKS, "press_button", "wander") if feasible(w, n)]
    p = np.array([WEIGHTS.get(n, 1.0) * REPEAT_FACTOR ** done.count(n) for n in names])
    return str(rng.choice(names, p=p / p.sum()))
