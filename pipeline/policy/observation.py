"""What a policy may see at run time: the robot's own sensors, and nothing of the simulator.

``observation(obs)`` is the only thing ``rollout`` hands a policy, cue or sequencer each step: a
fresh dict of read-only numpy arrays under ``OBS_KEYS`` (the cameras' frames, the joint sensors, a
sensed tool position where the robot has one, and the goal cue located from the first frame). Any
other key an env puts in its observation is dropped, and a value that is not an array is refused,
so no handle on the world (``env.world``, ``env.tracker``) can ride along. The wrapped env's
scoring calls (``success``, ``progress``, ``subtask_success``, ``diagnostics``) are made by the
rollout loop after the policy has acted, never by the policy (``goal.GoalEnv`` forwards nothing
else). tests/deploy/test_isolation.py checks both.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from pipeline.errors import StageError

# frames: {camera: (H, W, 3) uint8}; joint_pos_rad, joint_vel_rad_s: (J,); ee_pos_m: (3,) m, a sensed
# tool position (else derived from the joints); target_px: (2,) (x, y) / size, the goal cue
OBS_KEYS = ("frames", "joint_pos_rad", "joint_vel_rad_s", "ee_pos_m", "target_px")


def _sealed(name: str, v: Any) -> np.ndarray:
    if not isinstance(v, (np.ndarray, np.generic, list, tuple, float, int)):
        raise StageError(f"observation {name!r} is a {type(v).__name__}, not an array. Fix: an env's observation "
                         "holds sensor arrays only (pipeline/policy/observation.py OBS_KEYS)")
    a = np.array(v)  # a copy: the policy cannot write back into the env's buffers either
    if a.dtype == object:
        raise StageError(f"observation {name!r} holds Python objects. Fix: give it as a numeric array")
    a.setflags(write=False)
    return a


def observation(obs: Mapping[str, Any]) -> dict[str, Any]:
    """An env's observation -> what the policy sees: ``OBS_KEYS`` only, as read-only array copies."""
    out: dict[str, Any] = {}
    for k in OBS_KEYS:
        if k not in obs:
            continue
        if k == "frames":
            out[k] = {str(cam): _sealed(f"frames/{cam}", f) for cam, f in dict(obs[k]).items()}
        else:
            out[k] = _sealed(k, obs[k])
    return out
