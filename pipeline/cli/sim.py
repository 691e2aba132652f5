"""`hand sim`: the simulated kitchen. `play` (play logs), `hand-demo` (one hand demo), `data`
(everything `make demo` needs, from the config's [sim] section) and `snapshot` (one frame per
camera as PNG)."""
from __future__ import annotations

import json
from pathlib import Path


def add(sub) -> None:
    p = sub.add_parser("sim", help="simulated kitchen: play logs, hand demos, snapshots",
                       description="Generate logs from the MuJoCo kitchen (see docs/sim.md). Existing files "
                       "with the same (seed-derived) name are kept, so re-running only adds what is missing.")
    s = p.add_subparsers(dest="sim_command", metavar="SUBCOMMAND", required=True)

    pl = s.add_parser("play", help="task-agnostic play logs, in parallel processes",
                      description="Write EPISODES task-agnostic play logs (MCAP) to --out; names derive from the "
                      "seed, so existing ones are kept. Prints a JSON summary.")
    pl.add_argument("--episodes", type=int, required=True, help="number of play logs")
    pl.add_argument("--out", required=True, help="output folder")
    pl.add_argument("--jobs", "-j", type=int, default=2, help="worker processes (default 2)")
    pl.add_argument("--seed", type=int, default=0, help="episode i uses seed * 100000 + i (default 0)")
    pl.add_argument("--steps", type=int, default=150, help="5 Hz control steps per log (default 150)")
    pl.add_argument("--image-size", type=int, default=128, help="square image size, px (default 128)")
    pl.add_argument("--world", default="kitchen", help="world variant (sim/worlds.py): kitchen (default) or "
                    "affordances (the grouped tasks' play mix)")
    pl.add_argument("--rest-grip", choices=("keep", "open"), default="keep", help="the gripper in the pauses between "
                    "primitives: keep the last command (default, every stored log) or open it, so every primitive "
                    "starts from an open gripper")
    pl.add_argument("--pot-on-stove-frac", type=float, default=0.0, metavar="F", help="the fraction of episodes "
                    "that start with the pot on the stove, as slide_pot leaves it (default 0, every stored log)")
    pl.add_argument("--pot-spread-m", type=float, default=0.0, metavar="M", help="widen the pot's start region by "
                    "M metres on every side (at most 0.08; default 0, every stored log)")
    pl.add_argument("--pot-colour", default="grey", help="the pot's look (sim.appearance.POT_COLOURS): grey "
                    "(default, every stored log; nearly the table's colour) or teal (a hue no other object has)")
    pl.set_defaults(func=main_play)

    hd = s.add_parser("hand-demo", help="one hand demonstration (the robot hidden)",
                      description="Write one hand demonstration of --task (MCAP, images only plus /sim/ ground "
                      "truth) to --out, optionally with the cameras shifted or an out-of-distribution scene.")
    from sim.tasks import GROUPED_TASKS, WORLD_TASKS

    hd.add_argument("--task", required=True, help=f"kitchen world: {', '.join(WORLD_TASKS['kitchen'])}; "
                    f"--world affordances adds {', '.join(GROUPED_TASKS)}")
    hd.add_argument("--world", default="kitchen", help="world variant (sim/worlds.py): kitchen (default) or "
                    "affordances (door part-open, the grouped tasks)")
    hd.add_argument("--camera-shift", type=float, default=0.0, metavar="DEG", help="orbit both cameras by DEG")
    hd.add_argument("--axis", choices=("yaw", "pitch"), default="yaw", help="camera shift axis (default yaw)")
    hd.add_argument("--ood", type=int, nargs="?", const=1, default=0, choices=(0, 1, 2),
                    help="out-of-distribution look (table, light, distractors): 1 the dev scene (default "
                         "with a bare --ood), 2 the test scene (reported only)")
    hd.add_argument("--subtasks", type=int, help="cook: perform the first N subtasks (default all 4)")
    hd.add_argument("--seed", type=int, default=1000, help="layout and timing seed (default 1000)")
    hd.add_argument("--image-size", type=int, default=128)
    hd.add_argument("--out", required=True, help="output folder")
    hd.set_defaults(func=main_hand)

    da = s.add_parser("data", help="generate what `make demo` needs ([sim] section; play/demo/probe folders)",
                      description="Generate the play logs, hand demos and probe demos that [sim] asks for into the "
                      "[dataset] folders (only those missing) and print a summary table.")
    from pipeline.cli.common import add_dataset_flags

    add_dataset_flags(da, run_flags=False)
    da.add_argument("-j", "--jobs", type=int, help="worker processes (default: [run] jobs = 2)")
    da.add_argument("--json", action="store_true", help="print the summary as JSON, not as a table")
    da.set_defaults(func=main_data)

    sn = s.add_parser("snapshot", help="one rendered frame per camera as PNG (the README picture)",
                      description="Render one frame per camera of a play scene and of a hand scene as PNG files.")
    sn.add_argument("--out", default="docs/img", help="folder for the PNG files (default docs/img)")
    sn.add_argument("--image-size", type=int, default=256, help="square render size in px (default 256)")
    sn.add_argument("--seed", type=int, default=3, help="scene seed (default 3)")
    sn.set_defaults(func=main_snapshot)


def _check(cond: bool, msg: str) -> None:
    from pipeline.config import check

    check(cond, msg)


def main_play(args) -> int:
    from sim.dataset import SimConfig, play_name, run_jobs

    _check(args.episodes >= 1, f"--episodes must be >= 1, got {args.episodes}")
    _check(args.jobs >= 1, f"--jobs must be >= 1, got {args.jobs}")
    c = SimConfig(episodes=args.episodes, steps_per_episode=args.steps, seed=args.seed, image_size=args.image_size,
                  world=args.world, rest_grip=args.rest_grip, pot_on_stove_frac=args.pot_on_stove_frac,
                  pot_spread_m=args.pot_spread_m, pot_colour=args.pot_colour)
    out = Path(args.out)
    jobs = [("play", {"seed": c.seed * 100000 + i, "steps": c.steps_per_episode, "image_size": c.image_size,
                      **c.play_options()},
             out / play_name(c.seed, i)) for i in range(c.episodes)]
    todo = [j for j in jobs if not j[2].exists()]
    res = run_jobs(todo, args.jobs, c.jpeg_quality)
    print(json.dumps({"out": str(out), "generated": len(res), "kept": len(jobs) - len(todo),
                      "steps": sum(r["steps"] for r in res)}))
    return 0


def main_hand(args) -> int:
    from sim.dataset import demo_name, run_jobs
    from sim.handdemo import subtasks_for
    from sim.tasks import check_world_task

    subs = subtasks_for(args.task, args.subtasks)
    check_world_task(args.world, args.task)
    _check(0 <= args.camera_shift < 60, f"--camera-shift must be in [0, 60) degrees, got {args.camera_shift}")
    kw = {"task": args.task, "seed": args.seed, "camera_shift_deg": args.camera_shift, "axis": args.axis,
          "ood": args.ood, "n_subtasks": args.subtasks, "image_size": args.image_size,
          **({"world": args.world} if args.world != "kitchen" else {})}
    n = len(subs) if args.subtasks is not None else None
    path = Path(args.out) / demo_name(args.task, args.seed, args.camera_shift, args.axis, args.ood, n)
    res = run_jobs([("hand", kw, path)], 1, 90)[0]
    print(json.dumps(res))
    return 0


def main_data(args) -> int:
    from pipeline.cli.common import project
    from pipeline.cli.output import job_bar, sim_table
    from sim.dataset import ensure_demo_data

    cfg = project(args)
    ds = cfg.dataset
    summary = ensure_demo_data(dict(cfg.sim), cfg.resolve(ds.play[0]),
                               cfg.resolve(ds.demo[0]) if ds.demo else None,
                               cfg.resolve(ds.probe[0]) if ds.probe else None, jobs=cfg.run.jobs,
                               progress=job_bar("simulating logs", "log", cfg.run.progress))
    summary.pop("config", None)
    print(json.dumps(summary, indent=1) if args.json else f"simulated data ready in {summary['seconds']} s\n"
          + sim_table(summary))
    return 0


def main_snapshot(args) -> int:
    from sim.snapshot import snapshot

    for p in snapshot(Path(args.out), args.image_size, args.seed):
        print(p)
    return 0
