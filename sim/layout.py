"""Where things are on the table. World frame: x right, y away from the robot base, z up, metres;
the table top is z = 0 and the arm's base stands at the origin.

Fixtures (microwave, button, stove, knob) stay put; movable objects are sampled in their regions
at every reset (``sample_layout``), with a minimum clearance between them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import ConfigError

# Arm (WidowX-like proportions, slightly longer links so the whole table is reachable).
SHOULDER_Z_M = 0.12
UPPER_ARM_M = 0.30
FOREARM_M = 0.30  # elbow -> wrist, in two capsules with forearm_roll between them
WRIST_TO_TCP_M = 0.145  # wrist pitch axis -> tool centre point between the fingertips

# Fixtures.
MICROWAVE_XY = (-0.30, 0.50)
MICROWAVE_HALF = (0.10, 0.08, 0.07)
DOOR_HINGE_XY = (-0.20, 0.415)  # right front corner; the door extends towards -x when closed
DOOR_WIDTH_M = 0.20
BUTTON_XY = (0.22, 0.46)
BUTTON_TOP_Z = 0.046  # cap top at rest
BUTTON_TRAVEL_M = 0.012
STOVE_XY = (0.20, 0.30)  # centre of the burner, where slide_pot takes the pot
KNOB_XY = (0.34, 0.15)
KNOB_LEVER_M = 0.055  # lever points +y at angle 0; turn_knob turns it counter-clockwise

# Movable objects: (x range, y range) of the centre.
REGIONS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "green_block": ((-0.06, 0.08), (0.46, 0.54)),
    "red_block": ((-0.12, 0.12), (0.40, 0.58)),
    "blue_block": ((-0.12, 0.12), (0.40, 0.58)),
    "pot": ((-0.03, 0.03), (0.28, 0.32)),
    "carrot": ((-0.13, -0.06), (0.19, 0.25)),
    "lid": ((0.10, 0.16), (0.12, 0.16)),
}
OOD_REGIONS = {"purple_block": ((-0.12, 0.12), (0.40, 0.58)), "cyan_block": ((0.26, 0.36), (0.28, 0.36))}
CLEARANCE_M = {"green_block": 0.03, "red_block": 0.03, "blue_block": 0.03, "pot": 0.07, "carrot": 0.04,
               "lid": 0.06, "purple_block": 0.03, "cyan_block": 0.03}
BLOCK_HALF_M = 0.02
POT_HALF_M = 0.05  # outer half width of the square pot
POT_WALL_TOP_Z = 0.054
LID_HALF_M = 0.056
CARROT_RADIUS_M = 0.012
CARROT_HALF_LEN_M = 0.03
DOOR_OPEN_DEG = (45.0, 100.0)  # sampled opening angle at reset


@dataclass(frozen=True)
class Layout:
    xy: dict[str, tuple[float, float]]  # object -> centre (x, y) m
    yaw: dict[str, float]  # object -> rotation about z, rad
    door_deg: float


def sample_layout(rng: np.random.Generator, objects: list[str], regions_override: dict | None = None,
                  door_deg: tuple[float, float] = DOOR_OPEN_DEG) -> Layout:
    """Rejection-sample object centres in their regions with pairwise clearance; ``regions_override``
    replaces some regions and ``door_deg`` the door's opening range (a world variant, sim/worlds.py)."""
    regions = {**REGIONS, **OOD_REGIONS, **(regions_override or {})}
    for _ in range(200):
        xy: dict[str, tuple[float, float]] = {}
        ok = True
        for name in objects:
            (x0, x1), (y0, y1) = regions[name]
            p = (float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)))
            for other, q in xy.items():
                if np.hypot(p[0] - q[0], p[1] - q[1]) < CLEARANCE_M[name] + CLEARANCE_M[other]:
                    ok = False
            if not ok:
                break
            xy[name] = p
        if ok:
            yaw = {n: float(rng.uniform(-0.4, 0.4)) if n.endswith("block") or n == "carrot" else 0.0 for n in objects}
            return Layout(xy, yaw, float(rng.uniform(*door_deg)))
    raise ConfigError(f"could not place {objects} without overlap in 200 tries. Fix: widen sim.layout.REGIONS "
                      "or lower CLEARANCE_M")
