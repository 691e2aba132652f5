"""Why HAND's close_microwave fails: the door, the tool centre and the goal cue, trial by trial.

Re-rolls the stored HAND adapters of every close demo of a config (every fine-tune seed) on the
trial seeds their `evaluate.hand*` artefact used, exactly as the evaluate stage does (GoalEnv with
the `goal_vote.hand` colour, the same ChunkRunner settings, one torch thread), and checks that each
re-roll reproduces the stored success. Per trial it prints, from sim state (scoring only):

- the door: its angle at reset (deg), the lowest angle reached, the angle at the end;
- the tool centre relative to the door, in the door's frame: ``s`` along hinge -> free edge (m, the
  door spans 0-0.20; the play primitive pushes at 0.14), ``n`` off the outer face (> 0 in front of it,
  the closing side; the primitive's tcp sits at 0.024), ``z``; the closest xy distance to the door
  slab, the steps spent touching its outer face (0 < n < 0.045, -0.01 < s < 0.21, z < 0.14), and the
  first step it touched;
- a class for the trial: ``ok`` (closed), ``short`` (touched the outer face and turned the door by
  >= 10 deg but not to the 5 deg the detector wants), ``touch`` (touched it, < 10 deg), ``inside``
  (near the door only from the inner face or behind the hinge), ``knob`` (no door touch; came down
  (z < 8 cm) within 6 cm xy of the stove knob, the other white fixture), ``near`` (within 4 cm of the door,
  no touch), ``never`` (never within 4 cm);
- the goal cue: ``target_px`` (x, y in px of the 128 px external view) against where the door's
  contact point (the primitive's, 0.14 m out from the hinge, z 0.07) and the microwave body project
  in the episode's first frame, and what the goal colour's pixels are (segmentation render: share of
  the microwave body, the door, the knob, other);
- per demo, what retrieval gave: the ground-truth label of each retrieved window of the first
  query (share of windows and of retrieval weight that are a close), and the goal vote.

    MUJOCO_GL=egl .venv/bin/python experiments/diag_close.py --store .hand/store --config configs/dev_benchmark.toml
    MUJOCO_GL=egl .venv/bin/python experiments/diag_close.py --store .hand/store --config configs/benchmark.toml
        # test: diagnosis only; run both from the root of the clone that ran `make benchmark` (its store)
    ... --play-cues     # per play primitive: sub-trajectories whose goal is the close evaluation's cue
    ... --policy base   # the base alone with the same colour (dev: compared with the stored evaluate.base)

The last line of its output is a JSON summary. Ground truth is read for diagnosis only.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
from collections import Counter
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

TASK = "close_microwave"
TOUCH_N_M, NEAR_M = 0.045, 0.04


def door_frame(w, tcp):
    """tcp (3,) -> (s, n, z, d_xy): along the door from the hinge, off its outer face, height, and the
    xy distance to the door's slab (0 inside it)."""
    import numpy as np
    from sim import layout as L
    th = w.joint("microwave_door")
    d = np.array([-np.cos(th), -np.sin(th)])  # hinge -> free edge
    n = np.array([np.sin(th), -np.cos(th)])  # outer face normal (the closing side)
    rel = tcp[:2] - np.asarray(L.DOOR_HINGE_XY)
    s, nn = float(rel @ d), float(rel @ n)
    ds = max(0.0, -s, s - L.DOOR_WIDTH_M)
    dn = max(0.0, abs(nn) - 0.005)
    return s, nn, float(tcp[2]), float(np.hypot(ds, dn))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store", help="the store `make benchmark` built")
    ap.add_argument("--config", default="configs/dev_benchmark.toml")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--trials", type=int, default=0, help="first N trials per adapter only (0: all)")
    ap.add_argument("--policy", choices=("hand", "base"), default="hand",
                    help="base: the pretrained base alone, with the HAND vote's colour (one pass over the trial "
                         "seeds; compared with the stored evaluate.base of that colour where the config ran one)")
    ap.add_argument("--play-cues", action="store_true", help="print, per play primitive, how many of its "
                    "sub-trajectories have the close evaluation's cue as their goal, then stop")
    ap.add_argument("--retrieval-only", action="store_true", help="print the retrieval lines only")
    ap.add_argument("--path-every", type=int, default=4, help="print the door angle every N steps")
    a = ap.parse_args()

    import mujoco
    import numpy as np
    import torch

    from pipeline.policy.envs import ENVS, task_horizon
    from pipeline.policy.goal import GOAL_KEY, Cue, colour_centroid
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.embedding.objects import colour_bins
    from pipeline.project import load_project
    from pipeline.retrieval import labels as LB
    from pipeline.runner import DATASET, status
    from pipeline.stages.evaluate import EvaluateParams, goal_env
    from schemas.artefact import Artefact
    from sim import layout as L
    from sim.blind import target_point
    from sim.cameras import CAMERA_SPECS, project
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false"] + a.sets)
    st = open_store(a.store)
    seeds = int(cfg.run.policy_seeds) if hasattr(cfg.run, "policy_seeds") else 1
    tag = lambda k: "" if k == 0 else f".s{k}"  # noqa: E731  dags/graph.py _seed_tag
    nodes = ["pretrain", "groundtruth", "ingest", "goal", "retrieve.hand", "goal_vote.hand"]
    nodes += [f"{n}{tag(k)}" for k in range(seeds) for n in ("finetune.hand", "evaluate.hand", "evaluate.base")]
    plan = status(st, cfg, nodes)
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    seed_of = {lg.log_id: int(m.group(1)) for lg in plan.logs.get("demo", [])
               if (m := re.search(r"_s(\d+)\.", Path(str(lg.path)).name))}
    ep0 = cfg.stage_params("evaluate")
    print(f"# config {a.config}  store {a.store}  fine-tune seeds {seeds}  base {plan.out['pretrain'][DATASET].output[:12]}")

    # ---- retrieval per close demo (ground truth, diagnosis only) ----
    demos = {}
    for lid, oc in plan.out["evaluate.hand"].items():
        if oc.output and get(oc.output).meta["task"] == TASK:
            demos[lid] = seed_of.get(lid, -1)
    demos = dict(sorted(demos.items(), key=lambda kv: kv[1]))
    retr = {}
    eval_cue_px = (88.2, 43.8)  # the white (bin 36) centroid in every evaluation first frame (constant: fixtures; checked below)
    for lid, dseed in demos.items():
        r = get(plan.out["retrieve.hand"][lid].output)
        gv = get(plan.out["goal_vote.hand"][lid].output)
        ra = r.arrays
        labs, wts, qs, offs, covs, lens, cues = [], [], [], [], [], [], []
        for j in range(len(ra["cost"])):
            plid = r.meta["log_ids"][int(ra["log_index"][j])]
            g = get(plan.out["groundtruth"][plid].output)
            s, e = (int(v) for v in ra["window"][j])
            ids, names = LB.task_ids(g), list(g.meta["labels"])
            lab = LB.window_label(ids, names, s, e)
            labs.append(lab)
            wts.append(float(ra["weight"][j]))
            qs.append(int(ra["query"][j]))
            lens.append(e - s)
            # the window's goal cue in play (stage goal, px of 128) at its first frame
            cues.append(np.asarray(get(plan.out["goal"][plid].output).arrays["target_px"])[s] * 128)
            if lab == TASK:  # the play close primitive the window lies in: where the window starts in it
                c = names.index(TASK)
                mid = s + int(np.argmax(ids[s:e] == c))
                a0 = mid
                while a0 > 0 and ids[a0 - 1] == c:
                    a0 -= 1
                b0 = mid
                while b0 < len(ids) and ids[b0] == c:
                    b0 += 1
                offs.append((s - a0, e - s, round(float(ra["weight"][j]), 2)))
                covs.append(round((min(e, b0) - max(s, a0)) / (b0 - a0), 2))
        labs, wts, qs = np.array(labs, object), np.array(wts), np.array(qs)
        q0 = qs == 0
        cues = np.array(cues)
        white = np.linalg.norm(cues - np.asarray(eval_cue_px), axis=1) < 1.5  # the cue evaluation gives close
        close = labs == TASK
        retr[dseed] = {"queries": int(qs.max()) + 1, "query_windows": [[int(v) for v in qw] for qw in ra["query_window"]],
                       "demo_frames": int(get(plan.out["ingest"][lid].output).meta["n_frames"]) if "ingest" in plan.out else None, "windows_q0": int(q0.sum()),
                       "close_q0": int((close & q0).sum()),
                       "close_weight_share_q0": round(float(wts[close & q0].sum() / wts[q0].sum()), 3),
                       "close_all": int(close.sum()), "windows_all": int(len(labs)),
                       "close_weight_share_all": round(float(wts[close].sum() / wts.sum()), 3),
                       "labels_q0": Counter(str(x) for x in labs[q0]).most_common(),
                       "window_len_median": float(np.median(lens)),
                       "close_windows_with_eval_cue": int((white & close).sum()),
                       "close_weight_share_with_eval_cue": round(float(wts[white & close].sum() / wts.sum()), 3),
                       "other_windows_with_eval_cue": int((white & ~close).sum()),
                       "close_window_start_minus_primitive_start": sorted(o[0] for o in offs),
                       "close_windows_starting_within_5_frames": sum(o[0] <= 5 for o in offs),
                       "weight_share_close_starting_within_5_frames": round(sum(o[2] for o in offs if o[0] <= 5) / float(wts.sum()), 3),
                       "close_windows_offset_len_weight": sorted(offs),
                       "close_window_cover_of_primitive_median": float(np.median(covs)) if covs else None,
                       "vote_bin": gv.meta.get("colour_bin"),
                       "votes": {k: round(v, 1) for k, v in sorted(gv.meta.get("votes", {}).items(), key=lambda kv: -kv[1])}}
        print(f"retrieval demo {dseed}: {json.dumps(retr[dseed])}")

    if a.play_cues:  # which play sub-trajectories carry the cue evaluation gives close (stage goal, ground-truth labels)
        from pipeline.policy.goal import segment_colour
        pp = status(st, cfg, ["goal", "paths", "groundtruth", "touch"])
        per: dict = {}
        for lg in plan.logs.get("play", []):
            lid = lg.log_id
            tp = np.asarray(get(pp.out["goal"][lid].output).arrays["target_px"]) * 128
            gt = get(pp.out["groundtruth"][lid].output)
            tc = get(pp.out["touch"][lid].output)
            ids, names, hist = LB.task_ids(gt), list(gt.meta["labels"]), np.asarray(tc.arrays["hist"])
            for si, (b0, b1) in enumerate(np.asarray(get(pp.out["paths"][lid].output).arrays["bounds"], int)):
                lab = str(LB.window_label(ids, names, int(b0), int(b1)))
                c = per.setdefault(lab, {"n": 0, "eval_cue_within_1.5px": 0, "colour_36": 0})
                c["n"] += 1
                c["eval_cue_within_1.5px"] += int(np.linalg.norm(tp[b0] - np.asarray(eval_cue_px)) < 1.5)
                c["colour_36"] += int(segment_colour(hist[si], float(tc.meta["tip_weight"])) == 36)
        for lab in sorted(per):
            print(f"play sub-trajectories {lab}: {json.dumps(per[lab])}")
        return
    if a.retrieval_only:
        return
    # ---- re-rolls ----
    torch.set_num_threads(1)
    env = None
    seg_r = None
    rows = []
    for lid, dseed in (demos.items() if a.policy == "hand" else list(demos.items())[:1]):
        for k in range(seeds):
            ev = get(plan.out[f"evaluate.hand{tag(k)}"][lid].output)
            ad = get(plan.out[f"finetune.hand{tag(k)}"][lid].output)
            goal = get(plan.out["goal_vote.hand"][lid].output)
            if a.policy == "base":
                ad, want = None, int(goal.meta["colour_bin"])
                same = [get(o.output) for o in plan.out[f"evaluate.base{tag(k)}"].values() if o.output]
                same = [e for e in same if e.meta["task"] == TASK and e.meta.get("goal_colour_bin") == want]
                ev = same[0] if same else ev  # no stored base run of this colour: "stored" is HAND's, ignore it
                print(f"# base alone, colour {want}, fine-tune seed slot {k}: stored base evaluation of this colour "
                      f"{'found' if same else 'absent (stored/match fields are HAND ones)'}")
            p = EvaluateParams(**{**ep0, **({"replica": k} if k else {})})
            model, norm = load_policy(base, ad)
            torch.manual_seed(p.seed)
            runner = ChunkRunner(model, norm, p.execution, p.ensemble_m, p.ensemble_newest_first, p.ensemble_gripper)
            if env is None:
                raw = ENVS.get(p.env)(p.image_size, model.cfg.cameras)
                env = goal_env(raw, base, goal)
                w = raw.world
                seg_r = mujoco.Renderer(w.model, p.image_size, p.image_size)
                seg_r.enable_segmentation_rendering()
                mw_body = w.model.body("microwave").id
                door_body = w.model.body("microwave_door").id
                knob_body = w.model.body("knob").id if any(w.model.body(i).name == "knob" for i in range(w.model.nbody)) else -1
            env.cue = Cue.from_meta(goal.meta)  # this demo's cue (GoalEnv)
            horizon = p.horizon or task_horizon(p.env, TASK)
            stored = np.asarray(ev.arrays["success"], bool)
            tseeds = np.asarray(ev.arrays["seed"])
            n = len(tseeds) if a.trials <= 0 else min(a.trials, len(tseeds))
            for i in range(n):
                tseed = int(tseeds[i])
                obs = env.reset(TASK, tseed)
                runner.reset()
                lay = w.layout
                th0 = w.joint("microwave_door")
                # the goal cue against the door's and the microwave's image positions, first frame
                cid = w.model.camera("external").id
                cpos, cmat = w.data.cam_xpos[cid], w.data.cam_xmat[cid].reshape(3, 3)
                cp = np.asarray(L.DOOR_HINGE_XY) + 0.14 * np.array([-np.cos(th0), -np.sin(th0)])
                dc = np.asarray(L.DOOR_HINGE_XY) + 0.10 * np.array([-np.cos(th0), -np.sin(th0)])
                pts = np.array([[*cp, 0.07], [*dc, 0.07], [*L.MICROWAVE_XY, 0.07]])
                px, _ = project(cpos, cmat, CAMERA_SPECS["external"].fovy_deg, p.image_size, p.image_size, pts)
                tgt = np.asarray(obs[GOAL_KEY], float) * p.image_size
                seg_r.update_scene(w.data, camera="external")
                seg = seg_r.render()
                geom_ids = seg[..., 0]
                bins = colour_bins(np.asarray(obs["frames"]["external"]))
                mask = bins == env.cue.colour_bin
                gid = geom_ids[mask]
                body = np.where(gid >= 0, w.model.geom_bodyid[np.clip(gid, 0, None)], -1)
                npx = int(mask.sum())
                share = {"microwave": float((body == mw_body).mean()) if npx else 0.0,
                         "door": float((body == door_body).mean()) if npx else 0.0,
                         "knob": float((body == knob_body).mean()) if npx else 0.0}
                share["other"] = 1.0 - sum(share.values()) if npx else 0.0
                # door pixels in view (the door colour is not an object colour)
                door_px = np.argwhere(np.isin(geom_ids, [g for g in range(w.model.ngeom) if w.model.geom_bodyid[g] == door_body]))
                door_c = door_px[:, ::-1].mean(0) + 0.5 if len(door_px) else np.array([np.nan, np.nan])
                # roll out, recording the door and the tcp in the door's frame
                tcp0 = w.tcp()
                moved_at, travel, prev = -1, 0.0, tcp0
                knob_min, knob_at, tcps = 9.0, -1, []
                ths, path, touch_steps, first_touch, inside_near = [th0], [], 0, -1, False
                ok = False
                for t in range(horizon):
                    s, nn, z, dxy = door_frame(w, w.tcp())
                    path.append((s, nn, z, dxy))
                    tcps.append(w.tcp())
                    if -0.01 < s < L.DOOR_WIDTH_M + 0.01 and 0 < nn < TOUCH_N_M and z < 0.14:
                        touch_steps += 1
                        first_touch = t if first_touch < 0 else first_touch
                    if dxy < NEAR_M and (nn < 0 or s < 0):
                        inside_near = True
                    obs = env.step(runner(obs))
                    cur = w.tcp()
                    if cur[2] < 0.08:
                        knob_min = min(knob_min, float(np.linalg.norm(cur[:2] - np.asarray(L.KNOB_XY))))
                        if knob_at < 0 and knob_min < 0.06:
                            knob_at = t + 1
                    travel += float(np.linalg.norm(cur - prev))
                    prev = cur
                    if moved_at < 0 and np.linalg.norm(cur - tcp0) > 0.03:
                        moved_at = t + 1
                    ths.append(w.joint("microwave_door"))
                    if env.success():
                        ok = True
                        break
                P = np.array(path)
                ths_d = np.rad2deg(np.array(ths))
                turned = float(ths_d[0] - ths_d.min())
                near = bool(P[:, 3].min() < NEAR_M)
                if ok:
                    cls = "ok"
                elif touch_steps and turned >= 10:
                    cls = "short"
                elif touch_steps:
                    cls = "touch"
                elif inside_near:
                    cls = "inside"
                elif knob_min < 0.06:
                    cls = "knob"
                elif near:
                    cls = "near"
                else:
                    cls = "never"
                j = int(np.argmin(P[:, 3]))
                tp = target_point(w, TASK)
                row = {"demo": dseed, "k": k, "seed": tseed, "stored": bool(stored[i]), "reroll": ok,
                       "match": bool(stored[i]) == ok, "class": cls, "steps": len(path),
                       "door0_deg": round(float(np.rad2deg(th0)), 1), "layout_door_deg": round(float(lay.door_deg), 1),
                       "door_min_deg": round(float(ths_d.min()), 1), "door_end_deg": round(float(ths_d[-1]), 1),
                       "turned_deg": round(turned, 1), "touch_steps": touch_steps, "first_touch": first_touch,
                       "min_door_dist_cm": round(float(P[:, 3].min()) * 100, 1),
                       "at_min": {"s_cm": round(P[j, 0] * 100, 1), "n_cm": round(P[j, 1] * 100, 1), "z_cm": round(P[j, 2] * 100, 1)},
                       "end": {"s_cm": round(P[-1, 0] * 100, 1), "n_cm": round(P[-1, 1] * 100, 1), "z_cm": round(P[-1, 2] * 100, 1)},
                       "knob_min_cm": round(knob_min * 100, 1), "knob_at_step": knob_at, "moved_3cm_at": moved_at, "travel_cm": round(travel * 100, 1),
                       "tcp_start": [round(float(v), 3) for v in tcp0], "tcp_end": [round(float(v), 3) for v in w.tcp()],
                       "stored_closest_xy_cm": round(float(ev.arrays["diag/closest_xy_m"][i]) * 100, 1),
                       "closest_xy_cm": round(float(env.diagnostics()["closest_xy_m"]) * 100, 1),
                       "target_px": [round(float(v), 1) for v in tgt],
                       "door_contact_px": [round(float(v), 1) for v in px[0]],
                       "door_centre_px": [round(float(v), 1) for v in px[1]],
                       "door_pixels_centroid": [round(float(v), 1) for v in door_c],
                       "microwave_px": [round(float(v), 1) for v in px[2]],
                       "target_minus_contact_px": [round(float(v), 1) for v in tgt - px[0]],
                       "cue_pixels": npx, "cue_share": {kk: round(v, 3) for kk, v in share.items()},
                       "tcp_target_dist_end_cm": round(float(np.linalg.norm(w.tcp()[:2] - tp[:2])) * 100, 1),
                       "door_path_deg": [round(float(v)) for v in ths_d[::a.path_every]],
                       "tcp_path_cm": [[round(float(v) * 100) for v in q] for q in tcps[::a.path_every]],
                       "objects": {kk: [round(float(x), 3) for x in v] for kk, v in lay.xy.items()}}
                rows.append(row)
                print(json.dumps(row), flush=True)

    # ---- summary ----
    def agg(sel):
        sel = list(sel)
        if not sel:
            return {}
        med = lambda key: round(float(np.median([r[key] for r in sel])), 1)  # noqa: E731
        return {"n": len(sel), "classes": Counter(r["class"] for r in sel).most_common(),
                "door0_deg_median": med("door0_deg"), "door0_deg_mean": round(float(np.mean([r["door0_deg"] for r in sel])), 1),
                "turned_deg_median": med("turned_deg"), "door_end_deg_median": med("door_end_deg"),
                "min_door_dist_cm_median": med("min_door_dist_cm"), "travel_cm_median": med("travel_cm"), "touch_steps_median": med("touch_steps"),
                "target_minus_contact_px_median": [round(float(np.median([r["target_minus_contact_px"][c] for r in sel])), 1) for c in (0, 1)],
                "cue_share_microwave_median": round(float(np.median([r["cue_share"]["microwave"] for r in sel])), 3),
                "cue_share_door_median": round(float(np.median([r["cue_share"]["door"] for r in sel])), 3)}

    ok_rows = [r for r in rows if r["reroll"]]
    bad_rows = [r for r in rows if not r["reroll"]]
    per_demo = {}
    for d in demos.values():
        rr = [r for r in rows if r["demo"] == d]
        per_demo[d] = {"success": sum(r["reroll"] for r in rr), "trials": len(rr),
                       "classes": Counter(r["class"] for r in rr).most_common(), "retrieval": retr[d]}
    # door angle bins: success by initial door angle
    edges = [40, 60, 70, 80, 90, 105]
    by_door = {}
    for lo, hi in zip(edges[:-1], edges[1:]):
        rr = [r for r in rows if lo <= r["door0_deg"] < hi]
        by_door[f"{lo}-{hi}"] = {"trials": len(rr), "success": sum(r["reroll"] for r in rr)}
    # the cue against the door angle: does target_px move with the door?
    d0 = np.array([r["door0_deg"] for r in rows])
    tx = np.array([r["target_px"][0] for r in rows])
    ty = np.array([r["target_px"][1] for r in rows])
    cx = np.array([r["door_contact_px"][0] for r in rows])
    cy = np.array([r["door_contact_px"][1] for r in rows])
    uniq = {}
    for r in rows:
        uniq.setdefault(r["seed"], r)
    u = list(uniq.values())
    ud0 = np.array([r["door0_deg"] for r in u])
    corr = lambda x, y: round(float(np.corrcoef(x, y)[0, 1]), 3) if len(x) > 2 and np.std(x) > 0 and np.std(y) > 0 else None  # noqa: E731
    print(json.dumps({"summary": True, "config": a.config, "trials": len(rows),
                      "reproduced": sum(r["match"] for r in rows), "success": len(ok_rows),
                      "success_rows": agg(ok_rows), "fail_rows": agg(bad_rows), "per_demo": per_demo,
                      "success_by_door0_deg": by_door,
                      "cue_vs_door_over_trial_seeds": {
                          "trial_seeds": len(u),
                          "target_px_x_range": [round(float(min(r["target_px"][0] for r in u)), 1), round(float(max(r["target_px"][0] for r in u)), 1)],
                          "target_px_y_range": [round(float(min(r["target_px"][1] for r in u)), 1), round(float(max(r["target_px"][1] for r in u)), 1)],
                          "contact_px_x_range": [round(float(min(r["door_contact_px"][0] for r in u)), 1), round(float(max(r["door_contact_px"][0] for r in u)), 1)],
                          "contact_px_y_range": [round(float(min(r["door_contact_px"][1] for r in u)), 1), round(float(max(r["door_contact_px"][1] for r in u)), 1)],
                          "corr_door0_target_x": corr(ud0, np.array([r["target_px"][0] for r in u])),
                          "corr_door0_target_y": corr(ud0, np.array([r["target_px"][1] for r in u])),
                          "corr_door0_contact_x": corr(ud0, np.array([r["door_contact_px"][0] for r in u])),
                          "corr_door0_contact_y": corr(ud0, np.array([r["door_contact_px"][1] for r in u]))},
                      "same_seed_same_target": all(abs(r["target_px"][0] - uniq[r["seed"]]["target_px"][0]) < 1e-6 for r in rows),
                      "n_rows_check": [len(d0), len(tx), len(ty), len(cx), len(cy)]}), flush=True)


if __name__ == "__main__":
    main()
