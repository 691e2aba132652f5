"""The task-agnostic "teleoperator": random primitives, paused between, written as play logs.

Per episode: reset to a random layout, pause 2-4 steps (zero action, so joint velocities drop to
~0), then repeatedly pick a feasible primitive (tasks and distractor play alike), perform it at
a random speed with action noise, pause again, until ``steps`` control steps are logged. There
are no stops inside a primitive. The full ``cook`` chain (slide_pot, put_object_in_pot,
put_lid_on_pot, turn_knob in that order, even with others between) is never completed in one
episode, so it is never in the play data as a unit. Besides the common ground truth, play logs
carry ``primitive_success`` (T, 1): 1 on the frames of a task primitive that reached its
success detector (attempts can fail: noise, a stall, an object knocked away).

``rest_grip``: what the gripper does in the pauses. "keep" (every stored log) holds the last
primitive's command, so a pick that follows a push starts with the fingers shut and opens them on
its first step only; "open" opens them in every pause, so every primitive starts from the open
gripper of a reset, and play shows a shut gripper opening at the end of each push (issue 27: the
state one cook subtask leaves is the next one's start).

``pot_on_stove_frac``: the fraction of episodes that start with the pot already on the stove, as
``slide_pot`` leaves it (0: every stored log). Cook's later subtasks happen with the pot there, and
play with the pot on the counter only does them there after a slide in the same episode (7 of 33
carrot placements in 80 kitchen logs: experiments/play_cook_states.py). The draw has its
own generator, so an episode that keeps its pot on the counter is the default's log, bit for bit.

``pot_spread_m``: widen the pot's start region (``sim.layout.REGIONS["pot"]``, 6 x 4 cm) by this on
every side, in play only (0: every stored log). With the pot always about the same place, the base
can carry the carrot and the lid to where a reset puts the pot without looking at it
(experiments/cook_transitions.py's ``missed_place_cm_from_counter_pot``).
"""
from __future__ import annotations

import numpy as np

from pipeline.errors import ConfigError
from schemas.contract import LogBundle
from sim import layout as L
from sim.operator import Driver, Style
from sim.primitives import PRIMITIVES
from sim.record import Recorder
from sim.tasks import COOK_SUBTASKS, DETECTORS
from sim.worlds import MAX_POT_SPREAD_M, REPEAT_FACTOR, REST_GRIPS  # a primitive's weight falls by REPEAT_FACTOR each time it was done

PRIMITIVE_MAX_STEPS = 60
STOVE_START_STREAM = 27  # the pot_on_stove_frac draw's own generator: np.random.default_rng([seed, 27])
STOVE_JITTER_M = 0.015  # where such a pot stands: the burner's centre +- this, per axis (slide_pot's detector: 4 cm)
STALL_STEPS, STALL_M = 3, 0.006  # abandon a primitive whose tcp moved < 6 mm over the last 3 steps
# Choice weights (others 1.0); close_microwave can happen once per episode, so it is favoured.
WEIGHTS = {"close_microwave": 1.5, "touch_block": 0.6, "push_block": 0.6, "pick_place_block": 0.5, "wander": 0.4}


def _on_table(w, name: str) -> bool:
    p = w.pos(name)
    return bool(p[2] < 0.03 and 0.15 < np.hypot(p[0], p[1]) < 0.56 and p[1] > 0.1)


def feasible(w, name: str) -> bool:
    if name == "close_microwave":
        return w.joint("microwave_door") > 0.35
    if name == "slide_pot":
        return not DETECTORS["slide_pot"](w) and np.linalg.norm(w.pos("pot")[:2] - L.STOVE_XY) < 0.3
    if name == "put_object_in_pot":
        return _on_table(w, "carrot") and not DETECTORS["put_lid_on_pot"](w)
    if name == "put_lid_on_pot":
        return _on_table(w, "lid") and w.pos("lid")[2] < 0.01
    if name == "turn_knob":
        return w.joint("knob") < 0.6
    if name == "reach_green_block":
        return _on_table(w, "green_block")
    if name in ("touch_block", "pick_place_block"):
        return _on_table(w, "red_block") and _on_table(w, "blue_block")
    return True


def completes_cook(done: list[str], name: str) -> bool:
    """Would doing ``name`` after ``done`` contain the cook chain as an ordered subsequence?"""
    k = 0
    for n in done + [name]:
        if k < len(COOK_SUBTASKS) and n == COOK_SUBTASKS[k]:
            k += 1
    return k == len(COOK_SUBTASKS)


def choose_kitchen(w, rng: np.random.Generator, done: list[str]) -> str:
    """The kitchen's next primitive: any feasible one that does not complete cook, favouring the new."""
    names = [n for n in PRIMITIVES if feasible(w, n) and not completes_cook(done, n)]
    p = np.array([WEIGHTS.get(n, 1.0) * REPEAT_FACTOR ** done.count(n) for n in names])  # favour the new
    return str(rng.choice(names, p=p / p.sum()))


def play_episode(seed: int, steps: int = 150, image_size: int = 128, cameras: tuple[str, ...] | None = None,
                 world: str = "kitchen", rest_grip: str = "keep", pot_on_stove_frac: float = 0.0,
                 pot_spread_m: float = 0.0, pot_colour: str = "grey") -> LogBundle:
    """One play log; ``world`` (sim/worlds.py) picks the scene's start and the play mix, ``rest_grip``
    (``REST_GRIPS``) the gripper in the pauses, ``pot_on_stove_frac`` how often the pot starts on the
    stove, ``pot_spread_m`` how much wider its start region is, ``pot_colour`` its look
    (``sim.appearance.POT_COLOURS``)."""
    from sim.cameras import CAMERAS
    from sim.play_grouped import choose_grouped
    from sim.primitives import GROUPED_PRIMITIVES
    from sim.scene import SceneOptions
    from sim.world import World
    from sim.worlds import world_spec

    world_spec(world)
    if rest_grip not in REST_GRIPS:
        raise ConfigError(f"rest_grip must be one of {REST_GRIPS}, got {rest_grip!r}. Fix: [sim] rest_grip = \"keep\"")
    if not 0.0 <= pot_on_stove_frac <= 1.0:
        raise ConfigError(f"pot_on_stove_frac must be in [0, 1], got {pot_on_stove_frac}. Fix: [sim] pot_on_stove_frac = 0")
    if not 0.0 <= pot_spread_m <= MAX_POT_SPREAD_M:
        raise ConfigError(f"pot_spread_m must be in [0, {MAX_POT_SPREAD_M}] m, got {pot_spread_m}. Fix: [sim] pot_spread_m = 0")
    choose, prims = (choose_kitchen, PRIMITIVES) if world == "kitchen" else (choose_grouped, GROUPED_PRIMITIVES)
    rng = np.random.default_rng(seed)
    w = World(SceneOptions(image_size=image_size, world=world, pot_colour=pot_colour), tuple(cameras or CAMERAS))
    (x0, x1), (y0, y1) = L.REGIONS["pot"]
    wider = {"pot": ((x0 - pot_spread_m, x1 + pot_spread_m), (y0 - pot_spread_m, y1 + pot_spread_m))}
    w.reset(rng, wider if pot_spread_m else None)
    stove = np.random.default_rng([seed, STOVE_START_STREAM])
    if pot_on_stove_frac and stove.random() < pot_on_stove_frac:
        w.place("pot", tuple(np.asarray(L.STOVE_XY) + stove.uniform(-STOVE_JITTER_M, STOVE_JITTER_M, 2)))
    rec = Recorder(w, seed, robot=True)
    driver = Driver(w, rng)
    grip, done, k = -1.0, [], 0
    ok = [0.0] * steps  # per frame: 1 if its primitive is a task that reached its success detector
    while len(rec) < steps:
        if rest_grip == "open":
            grip = -1.0
        for _ in range(int(rng.integers(2, 5))):  # pause: 2-4 still steps
            if len(rec) >= steps:
                break
            rec.observe(None, -1)
            rec.act(driver.hold(grip))
        name = choose(w, rng, done)
        driver.style = Style(speed_m=float(rng.uniform(0.018, 0.034)), noise_m=float(rng.uniform(0.0, 0.002)))
        w.mark_task_start()  # relative detectors (a push) measure this primitive from here
        gen = prims[name](w, rng)
        trail, start, reached, last_grip = [w.tcp()], len(rec), [False], grip
        if name in DETECTORS:
            w.on_chunk = lambda w_, n=name, r=reached: r.__setitem__(0, r[0] or DETECTORS[n](w_))
        for i, (target, grip) in enumerate(gen):
            if len(rec) >= steps or i >= PRIMITIVE_MAX_STEPS:
                break
            if len(trail) > STALL_STEPS and np.linalg.norm(trail[-1] - trail[-1 - STALL_STEPS]) < STALL_M:
                break  # stuck against something: give up, as an operator would (no stops inside a primitive)
            rec.observe(name, k)
            rec.act(driver.action(target, grip))
            trail = trail + [w.tcp()] if grip == last_grip else [w.tcp()]  # grasping is slow: no stall then
            last_grip = grip
        w.on_chunk = None
        ok[start:len(rec)] = [float(reached[0])] * (len(rec) - start)
        done.append(name)
        k += 1
    b = rec.bundle()
    b.sim["primitive_success"] = np.asarray(ok[:steps], np.float64).reshape(-1, 1)  # (T, 1)
    return b
