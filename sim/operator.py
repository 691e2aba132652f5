"""From primitive targets to actions: speed, noise and smoothing (``Style``), and the scripted expert.

``Driver.action(target, grip)`` moves the tool centre point towards ``target`` by at most
``speed_m`` per step, plus Gaussian noise, optionally low-passed (hands move smoothly).
``Expert(env)`` performs the env's current task (its subtasks in order) and is what the
success-rate tests and ``bench/bench_sim.py`` run.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

from sim import ACTION_DIM, MAX_DELTA_M
from sim.primitives import ALL_PRIMITIVES, Step


@dataclass(frozen=True)
class Style:
    speed_m: float = 0.03  # max tcp displacement per control step (0.15 m/s at 5 Hz)
    noise_m: float = 0.0  # std of the noise added to every moving step
    smooth: float = 0.0  # weight of the previous displacement (0 = none; hands use ~0.4)
    min_step_m: float = 0.006  # moving steps go at least this far unless the target is closer


class Driver:
    def __init__(self, world, rng: np.random.Generator, style: Style = Style()):
        self.w, self.rng, self.style = world, rng, style
        self.prev = np.zeros(3)

    def action(self, target: np.ndarray, grip: float) -> np.ndarray:
        s = self.style
        delta = np.asarray(target, float) - self.w.tcp()
        dist = float(np.linalg.norm(delta))
        step = delta * (min(max(s.min_step_m, min(dist, s.speed_m)), dist) / max(dist, 1e-9))
        if s.smooth:
            step = s.smooth * self.prev + (1 - s.smooth) * step
        if s.noise_m:
            step = step + self.rng.normal(0.0, s.noise_m, 3)
        self.prev = step
        a = np.zeros(ACTION_DIM)
        a[:3] = np.clip(step, -MAX_DELTA_M, MAX_DELTA_M)
        a[3] = grip
        return a

    def hold(self, grip: float) -> np.ndarray:
        self.prev = np.zeros(3)
        a = np.zeros(ACTION_DIM)
        a[3] = grip
        return a


def chain(world, rng, names: tuple[str, ...]) -> Iterator[Step]:
    for name in names:
        yield from ALL_PRIMITIVES[name](world, rng)


class Expert:
    """Scripted expert for ``env``'s current task: ``act()`` -> (ACTION_DIM,) action."""

    def __init__(self, env, seed: int = 0, style: Style = Style()):
        from sim.tasks import TASKS

        self.env = env
        rng = np.random.default_rng(seed)
        self.driver = Driver(env.world, rng, style)
        self.steps = chain(env.world, rng, TASKS[env.task].subtasks)
        self.grip = -1.0
        self.done = False  # True once every primitive has run (then it holds still)

    def act(self) -> np.ndarray:
        try:
            target, self.grip = next(self.steps)
        except StopIteration:
            self.done = True
            return self.driver.hold(self.grip)
        return self.driver.action(target, self.grip)
