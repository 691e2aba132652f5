"""Derived proprio arrays: the end-effector (tool-centre) position, ``ee_pos_m`` (..., 3) m.

The policy's proprio token can name ``ee_pos_m`` in ``proprio_keys`` (issue 11: with joint angles
alone the tool centre is known only through a nonlinear map; ``experiments/linear_probe.py`` places the
block relative to it to 5.9 cm from colour features + joint angles, 1.0 cm with the tool-centre
position). An episode or observation that carries ``ee_pos_m`` (ingested from an ``/ee_pose``
topic, see schemas/LOG_CONTRACT.md) is used as is; otherwise it comes from forward kinematics
of the robot model named by ``EE_MODEL`` over ``joint_pos_rad``.
"""
from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from pipeline.errors import StageError
from pipeline.registry import Registry

EE_KEY = "ee_pos_m"
FK: Registry[Callable[[np.ndarray], np.ndarray]] = Registry("forward-kinematics model")
EE_MODEL = "kitchen_arm"  # the simulated kitchen's arm (sim/arm.py)


@FK.register("kitchen_arm")
def kitchen_arm(q: np.ndarray) -> np.ndarray:
    from sim.arm import fk

    return fk(q)


def derived(arrays: Mapping[str, np.ndarray], key: str) -> np.ndarray | None:
    """``arrays[key]``, or the derived array for a derivable key that is absent; None if neither."""
    if key in arrays:
        return np.asarray(arrays[key], np.float32)
    if key == EE_KEY and "joint_pos_rad" in arrays:
        try:
            return FK.get(EE_MODEL)(np.asarray(arrays["joint_pos_rad"])).astype(np.float32)
        except Exception as e:  # noqa: BLE001 - a robot model that does not fit these joints
            raise StageError(f"{EE_KEY}: forward kinematics {EE_MODEL!r} failed on joint_pos_rad ({e}). "
                             f"Fix: log /ee_pose (schemas/LOG_CONTRACT.md) or drop {EE_KEY} from proprio") from None
    return None
