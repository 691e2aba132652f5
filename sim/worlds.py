"""World variants: one scene, two ways of starting it and of playing in it.

``kitchen`` (the default) is the world every stored log, benchmark and ``make demo`` output was
made in: the door starts open 45-100 degrees and play mixes the kitchen tasks with distractors.
``affordances`` is the world where the motion matters: the evaluated tasks come in groups that
share an object and differ only in what the hand does with it (``sim.tasks.GROUPS``); the door
starts part-open (25-55 degrees) so it can be opened or closed, its handle can be grasped, the
green block has clear lanes to its left and right, and play covers every behaviour of a group
about equally (``sim.play_grouped``). Pick one with ``[sim] world``; the kitchen path never
reads this module's other variants, so its logs stay byte-identical.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.errors import ConfigError
from sim import layout as L

REPEAT_FACTOR = 0.35  # a primitive's weight is multiplied by this for each time it was done this episode
MAX_POT_SPREAD_M = 0.08  # play's widest pot start region (sim.play): wider reaches the stove, the carrot's and the lid's
REST_GRIPS = ("keep", "open")  # the gripper in play's pauses between primitives (sim.play.play_episode)


@dataclass(frozen=True)
class WorldSpec:
    name: str
    door_deg: tuple[float, float]  # sampled opening angle of the microwave door at reset
    regions: dict = field(default_factory=dict)  # overrides of sim.layout.REGIONS / OOD_REGIONS
    door_graspable: bool = False  # closing the effector at the door handle holds the door
    # the door panel's colour (None: sim.appearance's dark door). An aqua door (sim.appearance.DOOR_AQUA)
    # was tried here and not adopted (docs/findings/affordances.md); experiments swap it in with
    # dataclasses.replace
    door_rgba: tuple | None = None


KITCHEN = WorldSpec("kitchen", L.DOOR_OPEN_DEG)
AFFORDANCES = WorldSpec(
    "affordances", (25.0, 55.0),
    regions={
        # the green block in the middle, with about 6 cm of free table to its left and right
        "green_block": ((-0.03, 0.05), (0.45, 0.50)),
        # the distractor blocks behind and in front of its lanes, not in them
        "red_block": ((-0.12, 0.14), (0.57, 0.59)),
        "blue_block": ((-0.12, 0.14), (0.36, 0.39)),
        "purple_block": ((-0.12, 0.14), (0.57, 0.59)),
    },
    door_graspable=True)
WORLDS: dict[str, WorldSpec] = {w.name: w for w in (KITCHEN, AFFORDANCES)}


def world_spec(name: str) -> WorldSpec:
    if name not in WORLDS:
        raise ConfigError(f"unknown world {name!r}; worlds: {sorted(WORLDS)}. Fix: [sim] world = \"kitchen\" "
                          f"(the default) or \"affordances\" (the grouped tasks)")
    return WORLDS[name]
