"""Scripted primitives: closed-loop generators of (tool-centre-point target (3,) m, gripper command).

Each primitive reads the world's state every control step (so it pushes a door along its
current angle, follows a sliding pot, ...), and ends with a short retreat upwards. The same
generators drive the gripper (play data, expert) and the hand (hand demos); ``w.opts.robot``
picks the few effector-specific offsets. ``sim.operator.Driver`` turns targets into actions.
``PRIMITIVES`` is the kitchen's play mix (its order is ``PLAY_LABELS``, written in every stored
log: append nothing there); ``GROUPED_PRIMITIVES`` the affordances world's (sim/worlds.py).
"""
from __future__ import annotations

from typing import Callable, Iterator

import numpy as np

from sim import layout as L
from sim.tasks import DETECTORS, PUSH_M

Step = tuple[np.ndarray, float]  # (tcp target (3,) m, gripper command: +1 close, -1 open)
Primitive = Callable[..., Iterator[Step]]
OPEN, CLOSE = -1.0, 1.0
PASS_TOL_M = 0.02  # via points: pass through without stopping
AT_TOL_M = 0.008  # contact points


def goto(w, target, grip: float, tol: float = PASS_TOL_M, max_steps: int = 30) -> Iterator[Step]:
    """Yield ``target`` (an array or a function of nothing) until the tcp is within ``tol``."""
    for _ in range(max_steps):
        t = np.asarray(target() if callable(target) else target, float)
        if np.linalg.norm(t - w.tcp()) < tol:
            return
        yield t, grip


def push(w, target: Callable[[], np.ndarray], done: Callable[[], bool], grip: float, max_steps: int = 40):
    for _ in range(max_steps):
        if done():
            return
        yield np.asarray(target(), float), grip


def retreat(w, grip: float, up_m: float = 0.08) -> Iterator[Step]:
    p = w.tcp()
    yield from goto(w, np.array([p[0], p[1], min(p[2] + up_m, 0.24)]), grip)


def _at(xy, z: float) -> np.ndarray:
    return np.array([xy[0], xy[1], z])


def _grasp_dz(w) -> float:
    return 0.0 if w.opts.robot else 0.02  # the hand grasps from just above (the weld pulls the object in)


def reach_block(w, rng, name: str = "green_block") -> Iterator[Step]:
    b = lambda: w.pos(name)  # noqa: E731
    yield from goto(w, lambda: b() + [0, 0, 0.10], CLOSE)
    yield from goto(w, lambda: b() + [0, 0, L.BLOCK_HALF_M + 0.015], CLOSE, AT_TOL_M)
    yield from retreat(w, CLOSE)


def press_button(w, rng) -> Iterator[Step]:
    xy = L.BUTTON_XY
    yield from goto(w, _at(xy, 0.11), CLOSE)
    yield from goto(w, _at(xy, L.BUTTON_TOP_Z + 0.004), CLOSE, AT_TOL_M)
    yield from push(w, lambda: _at(xy, L.BUTTON_TOP_Z - 0.016), lambda: DETECTORS["press_button"](w), CLOSE, 6)
    yield from retreat(w, CLOSE, 0.07)


def close_microwave(w, rng) -> Iterator[Step]:
    hinge = np.asarray(L.DOOR_HINGE_XY)
    r, c, z = 0.14, 0.024, 0.07  # contact radius along the door, tcp offset from its face, height

    def on_door(theta: float, off: float) -> np.ndarray:
        d = np.array([-np.cos(theta), -np.sin(theta)])  # hinge -> free edge
        n = np.array([np.sin(theta), -np.cos(theta)])  # outer face normal
        return _at(hinge + r * d + off * n, z)

    th = lambda: w.joint("microwave_door")  # noqa: E731
    yield from goto(w, lambda: on_door(th() + 0.05, 0.07) + [0, 0, 0.04], CLOSE)
    yield from goto(w, lambda: on_door(th(), c), CLOSE, AT_TOL_M)
    yield from push(w, lambda: on_door(max(th() - 0.35, -0.12), c), lambda: th() < 0.05, CLOSE, 30)
    p = w.tcp()
    yield from goto(w, np.array([p[0] + 0.02, p[1] - 0.08, p[2] + 0.06]), CLOSE)


def slide_pot(w, rng) -> Iterator[Step]:
    goal = np.asarray(L.STOVE_XY)
    pot = lambda: w.pos("pot")[:2]  # noqa: E731
    p0 = pot()
    u = (goal - p0) / max(np.linalg.norm(goal - p0), 1e-6)  # push along one straight line

    # the hand pushes with the side of its palm, which sits behind (-y of) its tcp and is wider
    side = np.array([0.0, 0.0 if w.opts.robot else 0.03])

    def behind(back: float) -> np.ndarray:
        # on the straight line p0 -> goal, ``back`` behind the pot's centre (no sideways drag)
        return _at(p0 + (np.dot(pot() - p0, u) - back) * u + side, 0.025)

    contact = L.POT_HALF_M + (0.02 if w.opts.robot else 0.042)  # pot centre -> tcp when touching the wall
    left = lambda: float(np.dot(goal - pot(), u))  # noqa: E731
    yield from goto(w, lambda: behind(contact + 0.03) + [0, 0, 0.08], CLOSE)
    yield from goto(w, lambda: behind(contact + 0.03), CLOSE, AT_TOL_M)
    # advance at most the distance still to go, so the pot stops on the burner instead of overshooting
    yield from push(w, lambda: behind(contact - min(0.025, max(left(), 0.0) + 0.006)), lambda: left() < 0.012,
                    CLOSE, 30)
    yield from retreat(w, CLOSE)


def grasp_and_lift(w, name: str, lift_z: float) -> Iterator[Step]:
    """Open above ``name``, descend, close on it, lift the tool centre to ``lift_z``."""
    g = lambda: w.grasp_point(name)  # noqa: E731
    zg = lambda: max(g()[2], 0.014) + _grasp_dz(w)  # noqa: E731
    yield from goto(w, lambda: _at(g(), zg() + 0.09), OPEN)
    yield from goto(w, lambda: _at(g(), zg()), OPEN, AT_TOL_M)
    yield from goto(w, lambda: _at(g(), zg() + 0.03), CLOSE, PASS_TOL_M, 2)
    yield from goto(w, lambda: _at(w.tcp(), lift_z), CLOSE)


def pick_and_place(w, rng, name: str, place: Callable[[], np.ndarray], release_z: float) -> Iterator[Step]:
    yield from grasp_and_lift(w, name, 0.16)
    yield from goto(w, lambda: _at(place(), 0.16), CLOSE)
    yield from goto(w, lambda: _at(place(), release_z), CLOSE, 0.012)
    p = w.tcp()
    yield p + [0, 0, 0.02], OPEN
    yield from retreat(w, OPEN, 0.06)


def release_z(w, subtask: str) -> float:
    """m: the tool centre's height over the pot where ``subtask``'s pick-and-place opens the gripper."""
    above = {"put_object_in_pot": 0.10, "put_lid_on_pot": L.POT_WALL_TOP_Z + 0.03}
    if subtask not in above:
        raise KeyError(f"{subtask!r} puts nothing in the pot; these do: {sorted(above)}")
    return above[subtask] + _grasp_dz(w)


def put_object_in_pot(w, rng) -> Iterator[Step]:
    yield from pick_and_place(w, rng, "carrot", lambda: w.pos("pot")[:2], release_z(w, "put_object_in_pot"))


def put_lid_on_pot(w, rng) -> Iterator[Step]:
    yield from pick_and_place(w, rng, "lid", lambda: w.pos("pot")[:2], release_z(w, "put_lid_on_pot"))


def turn_knob(w, rng) -> Iterator[Step]:
    k = np.asarray(L.KNOB_XY)
    r, z = 0.042, 0.02
    c = 0.022 if w.opts.robot else 0.045  # tcp -> lever face: the hand's fingers are wider

    def on_lever(phi: float, off: float) -> np.ndarray:
        lever = np.array([-np.sin(phi), np.cos(phi)])
        side = np.array([np.cos(phi), np.sin(phi)])  # the face that pushing counter-clockwise touches
        return _at(k + r * lever + off * side, z)

    phi = lambda: w.joint("knob")  # noqa: E731
    yield from goto(w, lambda: on_lever(phi(), 0.05) + [0, 0, 0.08], CLOSE)
    yield from goto(w, lambda: on_lever(phi(), c), CLOSE, AT_TOL_M)
    yield from push(w, lambda: on_lever(phi() + 0.45, c), lambda: phi() > 1.15, CLOSE, 30)
    yield from retreat(w, CLOSE)


# -- distractor play (never evaluated) ------------------------------------------------------------
def touch_block(w, rng) -> Iterator[Step]:
    yield from reach_block(w, rng, str(rng.choice(["red_block", "blue_block"])))


def push_block(w, rng) -> Iterator[Step]:
    name = str(rng.choice(["red_block", "blue_block", "green_block"]))
    a = rng.uniform(0, 2 * np.pi)
    u = np.array([np.cos(a), np.sin(a)])
    start = w.pos(name)[:2] - 0.05 * u
    yield from goto(w, _at(start, 0.09), CLOSE)
    yield from goto(w, _at(start, 0.02), CLOSE, AT_TOL_M)
    yield from goto(w, _at(start + rng.uniform(0.06, 0.10) * u, 0.02), CLOSE, AT_TOL_M, 12)
    yield from retreat(w, CLOSE)


def pick_place_block(w, rng) -> Iterator[Step]:
    name = str(rng.choice(["red_block", "blue_block"]))
    (x0, x1), (y0, y1) = L.REGIONS[name]
    dest = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
    yield from pick_and_place(w, rng, name, lambda: dest, 0.06)


def wander(w, rng) -> Iterator[Step]:
    for _ in range(int(rng.integers(1, 3))):
        p = np.array([rng.uniform(-0.15, 0.25), rng.uniform(0.2, 0.5), rng.uniform(0.08, 0.22)])
        yield from goto(w, p, float(rng.choice([OPEN, CLOSE])))


PRIMITIVES: dict[str, Primitive] = {
    "reach_green_block": reach_block, "press_button": press_button, "close_microwave": close_microwave,
    "slide_pot": slide_pot, "put_object_in_pot": put_object_in_pot, "put_lid_on_pot": put_lid_on_pot,
    "turn_knob": turn_knob, "touch_block": touch_block, "push_block": push_block,
    "pick_place_block": pick_place_block, "wander": wander,
}
PLAY_LABELS = tuple(PRIMITIVES)  # the values of sim/task_id index this tuple (kitchen world)


# -- the affordances world's behaviours (sim/worlds.py; never in the kitchen's play) -----------------
def _door_frame(theta: float) -> tuple[np.ndarray, np.ndarray]:
    """(2,) hinge -> free edge, (2,) the door's outer face normal, at door angle ``theta`` rad."""
    return np.array([-np.cos(theta), -np.sin(theta)]), np.array([np.sin(theta), -np.cos(theta)])


def open_microwave(w, rng) -> Iterator[Step]:
    """Grasp the handle from outside, pull the door along its arc past ~77 degrees, let go."""
    hinge = np.asarray(L.DOOR_HINGE_XY)
    r, z = L.DOOR_WIDTH_M - 0.02, 0.07  # the handle: along the door from the hinge, and its height
    # tcp -> door mid-plane, outside (the handle's face is at 0.02; sim.world.DOOR_GRASP_RADIUS_M), and
    # towards the hinge: the axis-aligned hand's fingers reach 6 cm ahead of its tcp
    off, along = (0.075, 0.0) if w.opts.robot else (0.09, 0.02)

    def at_handle(theta: float, o: float) -> np.ndarray:
        d, n = _door_frame(theta)
        return _at(hinge + (r - along) * d + o * n, z)

    th = lambda: w.joint("microwave_door")  # noqa: E731
    th0 = th()  # approach where the door is now: chasing it would push it shut
    yield from goto(w, at_handle(th0, off + 0.04) + [0, 0, 0.10], OPEN)  # above the microwave (0.14 m)
    yield from goto(w, at_handle(th0, off), OPEN, AT_TOL_M)
    yield from goto(w, lambda: at_handle(th(), off), CLOSE, PASS_TOL_M, 1)  # close on the handle
    yield from push(w, lambda: at_handle(min(th() + 0.35, 1.8), off), lambda: th() > 1.35, CLOSE, 30)
    p = w.tcp()
    yield p + [0, 0, 0.01], OPEN  # let go
    _, n = _door_frame(th())
    yield from goto(w, np.array([p[0] + 0.05 * n[0], p[1] + 0.05 * n[1], p[2] + 0.07]), OPEN)


def push_green_block(w, rng, sign: float) -> Iterator[Step]:
    """Push the green block along world x (``sign`` +1 right, -1 left) by ~5.5 cm, on a straight line."""
    u = np.array([sign, 0.0])
    p0 = w.pos("green_block")[:2]
    moved = lambda: float(np.dot(w.pos("green_block")[:2] - p0, u))  # noqa: E731  m along u
    # tool centre -> block centre when touching: the gripper's closed fingers, the side of the hand (a
    # little under, so the kinematic hand pushes rather than stops short)
    back = 0.032 if w.opts.robot else 0.045

    def behind(gap: float) -> np.ndarray:
        return _at(p0 + (moved() - back - gap) * u, 0.02)

    goal = PUSH_M + 0.015
    clear = 0.04 if w.opts.robot or sign > 0 else 0.05  # where it comes down, clear of the block (the thumb)
    yield from goto(w, lambda: behind(clear) + [0, 0, 0.07], CLOSE)
    yield from goto(w, lambda: behind(clear), CLOSE, AT_TOL_M)
    yield from push(w, lambda: behind(-min(0.02, max(goal - moved(), 0.0) + 0.005)), lambda: moved() > goal, CLOSE, 30)
    yield from retreat(w, CLOSE)


def push_green_block_left(w, rng) -> Iterator[Step]:
    yield from push_green_block(w, rng, -1.0)


def push_green_block_right(w, rng) -> Iterator[Step]:
    yield from push_green_block(w, rng, 1.0)


def tap_green_block(w, rng) -> Iterator[Step]:
    yield from reach_block(w, rng, "green_block")  # the closed hand touches its top and leaves


def pick_up_green_block(w, rng) -> Iterator[Step]:
    yield from grasp_and_lift(w, "green_block", 0.15)  # and holds it up


def place_green_block(w, rng) -> Iterator[Step]:
    """Play only, right after a pick: set the held block down somewhere else in its region."""
    from sim.worlds import AFFORDANCES

    (x0, x1), (y0, y1) = AFFORDANCES.regions["green_block"]
    dest = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
    yield from goto(w, _at(dest, 0.15), CLOSE)
    yield from goto(w, _at(dest, 0.045 + _grasp_dz(w)), CLOSE, 0.012)
    p = w.tcp()
    yield p + [0, 0, 0.02], OPEN
    yield from retreat(w, OPEN, 0.06)


GROUPED_PRIMITIVES: dict[str, Primitive] = {
    "open_microwave": open_microwave, "close_microwave": close_microwave,
    "push_green_block_left": push_green_block_left, "push_green_block_right": push_green_block_right,
    "tap_green_block": tap_green_block, "pick_up_green_block": pick_up_green_block,
    "place_green_block": place_green_block, "press_button": press_button, "wander": wander,
}
GROUPED_PLAY_LABELS = tuple(GROUPED_PRIMITIVES)  # sim/task_id in the affordances world's logs
PLAY_LABELS_BY_WORLD = {"kitchen": PLAY_LABELS, "affordances": GROUPED_PLAY_LABELS}
ALL_PRIMITIVES: dict[str, Primitive] = {**PRIMITIVES, **GROUPED_PRIMITIVES}  # by name, any world
