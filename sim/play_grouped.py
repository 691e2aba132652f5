"""The affordances world's play mix: every behaviour of a group about equally, on the same objects.

``choose_grouped(w, rng, done)`` picks the next primitive of a play episode (``sim.play`` runs
it): a group of ``sim.tasks.GROUPS`` that has a feasible behaviour, then one of those behaviours
(both favour what this episode did less often), or less often ``press_button`` (the standard task
on its own object) or ``wander``.
A pick is always followed by ``place_green_block`` (not evaluated), which sets the block down
elsewhere in its region, so the next behaviours start from another state. The door alternates by
itself: it opens from closed or part-open and closes from part-open or open.
"""
from __future__ import annotations

import numpy as np

from sim.worlds import REPEAT_FACTOR
from sim.tasks import GROUPS

EXTRAS = {"press_button": 0.35, "wander": 0.2}  # besides the groups (each weighs 1.0)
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
    """A group first (each with a feasible behaviour weighs 1, times ``REPEAT_FACTOR`` per time it
    was done this episode), then one of its feasible behaviours the same way; the extras weigh less."""
    if w.held == "green_block":
        return "place_green_block"
    options = {g: [t for t in ts if feasible(w, t)] for g, ts in GROUPS.items()}
    options = {g: ts for g, ts in options.items() if ts}
    options.update({n: [n] for n in EXTRAS})
    keys = list(options)
    p = np.array([EXTRAS.get(k, 1.0) * REPEAT_FACTOR ** sum(done.count(t) for t in GROUPS.get(k, (k,))) for k in keys])
    ts = options[str(rng.choice(keys, p=p / p.sum()))]
    q = np.array([REPEAT_FACTOR ** done.count(t) for t in ts])
    return str(rng.choice(ts, p=q / q.sum()))
