"""Where does play do cook's later subtasks? (issue 27; play data only, no policy)

cook's subtasks 2-4 start where the one before ends: the pot on the stove, the carrot in it, the lid
on. A base can only learn a subtask in the scene it sees it in. This counts, over play logs simulated
with the kitchen play folder's seeds (``sim.play.play_episode`` at 32 px), every time play's operator
starts a cook primitive (an attempt: noise or a stall can fail it), by the scene at its start (the
pot on the stove or not, by the slide detector), by the primitive just before it, and by the gripper
command it starts from (shut after a push when ``rest_grip`` is "keep").

    MUJOCO_GL=egl .venv/bin/python experiments/play_cook_states.py [--logs 80] [--pot-on-stove-frac 0.5]

Output: experiments/play_cook_states.out (one ``## section`` per setting).
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--logs", type=int, default=80, help="play logs (the kitchen's play folder holds 80)")
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--rest-grip", default="keep", choices=("keep", "open"))
    ap.add_argument("--pot-on-stove-frac", type=float, default=0.0)
    a = ap.parse_args()

    import sim.play as play
    from sim.tasks import COOK_SUBTASKS, DETECTORS

    starts: list[dict] = []
    choose = play.choose_kitchen

    def logged(w, rng, done):  # the operator's choice, with the scene it is made in
        name = choose(w, rng, done)
        starts.append({"name": name, "prev": done[-1] if done else "(reset)", "pot_on_stove": bool(DETECTORS["slide_pot"](w)),
                       "grip_shut": bool(w.closed)})
        return name

    play.choose_kitchen = logged
    for i in range(a.logs):
        play.play_episode(i, a.steps, image_size=32, rest_grip=a.rest_grip, pot_on_stove_frac=a.pot_on_stove_frac)
    print(f"# {a.logs} play logs x {a.steps} steps, rest_grip {a.rest_grip}, pot_on_stove_frac {a.pot_on_stove_frac}")
    for sub in COOK_SUBTASKS:
        rows = [s for s in starts if s["name"] == sub]
        print(json.dumps({"primitive": sub, "n": len(rows),
                          "pot_on_stove": sum(s["pot_on_stove"] for s in rows),
                          "grip_shut": sum(s["grip_shut"] for s in rows),
                          "after_previous_cook_subtask": sum(s["prev"] == COOK_SUBTASKS[max(COOK_SUBTASKS.index(sub) - 1, 0)]
                                                             for s in rows) if sub != COOK_SUBTASKS[0] else None,
                          "after": dict(collections.Counter(s["prev"] for s in rows).most_common())}))


if __name__ == "__main__":
    main()
