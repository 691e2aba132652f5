"""Which pause rule ends a subtask where play's operator ends a primitive? (issue 27; play data only)

The pause sequencer (pipeline/policy/sequencer.py) moves the cue on when, at least ``min_steps``
after the last move, the arm's joint speed stays under ``still_speed_rad_s`` for ``still_steps``
steps. Play's labels say where each primitive ends (the operator's 2-4 step pauses), so on play
logs the rule can be scored without a policy:

- ``hit``: pauses in which the rule fires (it should fire in every one);
- ``false``: primitives inside which it fires (it should fire in none);
- ``late``: median steps from a pause's first frame to the firing.

Each rule runs over whole play logs, as at evaluation: its step counter starts at the log's start
and restarts at each firing. The play logs are simulated here at 32 px, with the seeds of the
kitchen's play folder (``sim.play.play_episode``, ``[sim] rest_grip`` as given).

    MUJOCO_GL=egl .venv/bin/python experiments/calibrate_sequencer.py [--logs 40] [--rest-grip keep]

Output: experiments/calibrate_sequencer.out.
"""
from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402


def score(logs, rule) -> dict:
    from pipeline.policy.sequencer import PauseSequencer

    hit = pauses = false = prims = 0
    late = []
    for vel, prim in logs:
        seq = PauseSequencer(10 ** 6, rule)  # never runs out of subtasks: every firing counts
        fired = [seq.step({"joint_vel_rad_s": v}) for v in vel]
        fire_at = set(np.nonzero(np.diff([0] + fired))[0].tolist())  # frame indices where k moved on
        runs, start = [], 0
        for t in range(1, len(prim) + 1):
            if t == len(prim) or (prim[t] < 0) != (prim[start] < 0) or (prim[t] >= 0 and prim[t] != prim[start]):
                runs.append((int(prim[start]), start, t))
                start = t
        for label, s, e in runs:
            inside = [t for t in fire_at if s <= t < e]
            if label < 0:
                if s == 0 or e == len(prim):
                    continue  # the reset's pause and a log cut short: no primitive ends there
                pauses += 1
                # a firing in the pause or the next primitive's first step (the speed lags a step)
                got = [t for t in fire_at if s <= t <= e]
                if got:
                    hit += 1
                    late.append(min(got) - s)
            else:
                prims += 1
                false += int(bool([t for t in inside if t > s + 1]))
    return {"pauses": pauses, "hit": hit, "primitives": prims, "false": false,
            "late_median": None if not late else float(np.median(late))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--logs", type=int, default=40)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--rest-grip", default="keep", choices=("keep", "open"))
    a = ap.parse_args()

    from pipeline.policy.sequencer import PauseRule
    from sim.play import play_episode

    logs = []
    for i in range(a.logs):
        b = play_episode(i, a.steps, image_size=32, rest_grip=a.rest_grip)  # seed 0 * 100000 + i: data/play's
        logs.append((np.asarray(b.joint_vel_rad_s, np.float64), np.asarray(b.sim["primitive_index"]).reshape(-1).astype(int)))
    print(f"# {a.logs} play logs x {a.steps} steps, rest_grip {a.rest_grip}", flush=True)
    for speed, still, min_steps in itertools.product((0.02, 0.05, 0.1, 0.2), (1, 2, 3), (5, 10)):
        rule = PauseRule(still_speed_rad_s=speed, still_steps=still, min_steps=min_steps)
        print(json.dumps({"still_speed_rad_s": speed, "still_steps": still, "min_steps": min_steps, **score(logs, rule)}),
              flush=True)


if __name__ == "__main__":
    main()
