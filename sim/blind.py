"""Scoring-side helpers for evaluation: where each task's object is, and a blind scripted baseline.

``target_point(w, subtask)`` is the point (3,) m that the tool centre must reach for a subtask,
read from the world's state. Evaluation records each trial's closest approach to it (in xy, and
the height gap at that moment); this is scoring only and never an input to a method.

``BlindActor`` is method ``blind``: the scripted expert's primitives run on a view of the world
in which every movable object sits at the centre of its sampling region
(``sim.layout.REGIONS``, or the world variant's own, sim/worlds.py), the microwave door at the middle
of its world's sampled opening angle, and the other fixtures at their reset state. In the affordances
world it runs the demonstrated behaviour's primitive (it is told the task, like every method), so its
rate there is the chance level of doing the right behaviour at the imagined object. It knows the scene's layout rules and where its own tool
centre is, but never looks at this episode's objects, so its success rate is the chance level
that a policy must beat by localising.
"""
from __future__ import annotations

import numpy as np

from sim import layout as L

_DOOR_R_M, _DOOR_Z_M = 0.14, 0.07  # contact radius along the door and height (sim.primitives.close_microwave)


def target_point(w, subtask: str) -> np.ndarray:
    """(3,) m: what the tool centre has to reach for ``subtask`` (an object's top or contact point)."""
    if subtask == "reach_green_block":
        return w.pos("green_block") + [0, 0, L.BLOCK_HALF_M]
    if subtask == "press_button":
        return np.array([*L.BUTTON_XY, L.BUTTON_TOP_Z])
    if subtask == "close_microwave":
        th = w.joint("microwave_door")
        return np.array([*(np.asarray(L.DOOR_HINGE_XY) + _DOOR_R_M * np.array([-np.cos(th), -np.sin(th)])), _DOOR_Z_M])
    if subtask == "slide_pot":
        return w.pos("pot")
    if subtask == "put_object_in_pot":
        return w.grasp_point("carrot")
    if subtask == "put_lid_on_pot":
        return w.grasp_point("lid")
    if subtask == "turn_knob":
        return np.array([*L.KNOB_XY, 0.02])
    if subtask == "open_microwave":
        return w.grasp_point("microwave_door")
    if subtask in ("push_green_block_left", "push_green_block_right", "pick_up_green_block"):
        return w.pos("green_block")
    if subtask == "tap_green_block":
        return w.pos("green_block") + [0, 0, L.BLOCK_HALF_M]
    raise KeyError(f"no target point for subtask {subtask!r}")


class _BlindWorld:
    """The world as a blind operator imagines it: region centres instead of object positions."""

    def __init__(self, w):
        self._w = w
        # the layout rules of this world (sim/worlds.py): its regions and its door's opening range
        self._regions = {n: (w.spec.regions or {}).get(n, r) for n, r in L.REGIONS.items()}
        self._z = {n: float(w.pos(n)[2]) for n in L.REGIONS if _has_body(w, n)}  # resting heights (layout rules)
        self._joints = {"microwave_door": float(np.deg2rad(np.mean(w.spec.door_deg)))}
        self._joints.update({j: w.joint(j) for j in ("button", "knob")})

    def pos(self, name: str) -> np.ndarray:
        if name in self._regions:
            (x0, x1), (y0, y1) = self._regions[name]
            return np.array([(x0 + x1) / 2, (y0 + y1) / 2, self._z.get(name, 0.0)])
        return self._w.pos(name)

    def grasp_point(self, name: str) -> np.ndarray:
        p = self.pos(name)
        return p + np.array([0, 0, 0.012]) if name == "lid" else p

    def joint(self, name: str) -> float:
        return self._joints.get(name, self._w.joint(name))

    def __getattr__(self, name):  # tcp(), held, opts, ...: the operator's own state
        return getattr(self._w, name)


def _has_body(w, name: str) -> bool:
    try:
        w.model.body(name)
    except KeyError:
        return False
    return True


class BlindActor:
    """``act(obs) -> action`` for ``sim.env.KitchenEnv``; call ``reset()`` after each env reset."""

    def __init__(self, env, seed: int = 0):
        self.env, self.seed = env, seed
        self.expert = None

    def reset(self) -> None:
        from sim.operator import Driver, chain
        from sim.tasks import TASKS

        rng = np.random.default_rng(self.seed)
        blind = _BlindWorld(self.env.world)
        self.driver = Driver(blind, rng)
        self.steps = chain(blind, rng, TASKS[self.env.task].subtasks)
        self.grip = -1.0

    def __call__(self, obs) -> np.ndarray:
        try:
            target, self.grip = next(self.steps)
        except StopIteration:
            return self.driver.hold(self.grip)
        return self.driver.action(target, self.grip)
