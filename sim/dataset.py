"""Generate the simulated datasets (play logs, hand demos, probes) where they are missing.

``ensure_demo_data(sim_cfg, play_dir, demo_dir, probe_dir)`` is what ``make demo`` calls: it is
idempotent (file names are fixed by the seeds, existing files are kept) and runs the episodes
in parallel processes. Scale up with ``[sim] episodes`` (and ``jobs``): 40 x 150 steps takes
about a minute on 2 cores; 20k transitions (``episodes = 134``) about three.

Each folder holds ``.sim_config.json``, the settings its files were made with; asking for
different content-changing settings (steps, image size, seed) in the same folder is an error
rather than a silent mix.
"""
from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable

from pipeline.config import build, check
from pipeline.errors import ConfigError
from sim.tasks import STANDARD_TASKS, TASKS, WORLD_TASKS

MANIFEST = ".sim_config.json"


@dataclass(frozen=True)
class SimConfig:
    episodes: int = 40  # play logs
    steps_per_episode: int = 150  # 5 Hz control steps per play log (30 s)
    seed: int = 0  # play episode i uses seed * 100000 + i
    image_size: int = 128  # px, square, both cameras
    jobs: int | None = None  # worker processes; None: the caller's jobs argument
    demo_seed: int = 1000  # hand demos (distinct from the play seeds, so layouts differ)
    # Several demos per task in the demo folder (the policy benchmark pools them, so one bad demo does
    # not decide a row). Empty: demo_seed alone. When set, demo_seed must be one of them.
    demo_seeds: tuple[int, ...] = ()
    # Probes (retrieval-only hand demos) for each of these seeds: the standard demos, the camera
    # shifts and the OOD scene, so every report figure is a mean over several demos. Empty: demo_seed.
    probe_seeds: tuple[int, ...] = ()  # for ps != demo_seed also the standard demos and cook
    demo_tasks: tuple[str, ...] = STANDARD_TASKS  # one hand demo each, plus cook below
    cook_subtasks: int = 4  # 0: no cook demo (the affordances world's play has none of its subtasks)
    probe_tasks: tuple[str, ...] = STANDARD_TASKS + ("put_lid_on_pot",)  # retrieval robustness probes
    probe_shifts_deg: tuple[float, ...] = (10.0, 20.0, 30.0)
    probe_axes: tuple[str, ...] = ("yaw", "pitch")
    probe_ood: bool = True  # OOD look per seed's split (sim/seeds.py): dev seeds 1, test seeds 2, others 1
    jpeg_quality: int = 90
    # The world variant (sim/worlds.py): "kitchen", what every stored log was made in, or "affordances",
    # the grouped tasks (sim.tasks.GROUPS) and their play mix; set demo_tasks/probe_tasks to match.
    world: str = "kitchen"
    # The gripper in play's pauses (sim.play.REST_GRIPS): "keep" (every stored log) or "open" (each
    # primitive starts from an open gripper). A folder holds one kind: it is in the manifest.
    rest_grip: str = "keep"
    # The fraction of play episodes whose pot starts on the stove (sim.play.play_episode); 0: every
    # stored log. In the manifest when set.
    pot_on_stove_frac: float = 0.0
    # How much wider play's pot start region is on every side, m (sim.play.play_episode); 0: every stored log.
    pot_spread_m: float = 0.0
    # The pot's look in play (sim.appearance.POT_COLOURS): "grey" (every stored log; nearly the table's
    # colour, outside every colour bin) or "teal". A play-side experiment setting (issue 27): hand demos
    # and `hand run evaluate` keep the grey pot; experiments/cook_transitions.py renders its env with it.
    pot_colour: str = "grey"

    def play_options(self) -> dict[str, Any]:
        """The play settings that differ from the kitchen's defaults: play jobs' extra kwargs and the
        play folder's manifest entries (a default kitchen folder's jobs and manifest read as they always did)."""
        out: dict[str, Any] = {"world": self.world} if self.world != "kitchen" else {}
        out.update({"rest_grip": self.rest_grip} if self.rest_grip != "keep" else {})
        out.update({"pot_on_stove_frac": self.pot_on_stove_frac} if self.pot_on_stove_frac else {})
        out.update({"pot_spread_m": self.pot_spread_m} if self.pot_spread_m else {})
        out.update({"pot_colour": self.pot_colour} if self.pot_colour != "grey" else {})
        return out

    def __post_init__(self):
        check(self.episodes >= 0, f"sim.episodes must be >= 0, got {self.episodes}")
        check(self.steps_per_episode >= 10, f"sim.steps_per_episode must be >= 10, got {self.steps_per_episode}")
        check(16 <= self.image_size <= 1024, f"sim.image_size must be in [16, 1024] px, got {self.image_size}")
        check(self.jobs is None or self.jobs >= 1, f"sim.jobs must be >= 1, got {self.jobs}")
        bad = [t for t in (*self.demo_tasks, *self.probe_tasks) if t not in TASKS]
        check(not bad, f"sim tasks {bad} unknown; tasks: {sorted(TASKS)}")
        from sim.appearance import POT_COLOURS
        from sim.worlds import MAX_POT_SPREAD_M, REST_GRIPS

        check(self.pot_colour in POT_COLOURS, f"sim.pot_colour must be one of {sorted(POT_COLOURS)}, got {self.pot_colour!r}")
        check(self.rest_grip in REST_GRIPS, f"sim.rest_grip must be one of {REST_GRIPS}, got {self.rest_grip!r}")
        check(0.0 <= self.pot_on_stove_frac <= 1.0, f"sim.pot_on_stove_frac must be in [0, 1], got {self.pot_on_stove_frac}")
        check(0.0 <= self.pot_spread_m <= MAX_POT_SPREAD_M,
              f"sim.pot_spread_m must be in [0, {MAX_POT_SPREAD_M}] m, got {self.pot_spread_m}")
        for key in ("pot_on_stove_frac", "pot_spread_m", "pot_colour"):
            check(getattr(self, key) in (0, "grey") or self.world == "kitchen",
                  f"sim.{key} is a kitchen play setting (its pot and stove), got world {self.world!r}. Fix: leave sim.{key} at its default")
        check(self.world in WORLD_TASKS, f"sim.world must be one of {sorted(WORLD_TASKS)}, got {self.world!r}")
        bad = [t for t in (*self.demo_tasks, *self.probe_tasks) if t not in WORLD_TASKS[self.world]]
        check(not bad, f"sim tasks {bad} are not evaluated in the {self.world} world; its tasks: "
              f"{list(WORLD_TASKS[self.world])}. Fix: set sim.demo_tasks/probe_tasks, or sim.world = \"affordances\"")
        check(0 <= self.cook_subtasks <= len(TASKS["cook"].subtasks),
              f"sim.cook_subtasks must be in [0, {len(TASKS['cook'].subtasks)}] (0: no cook demo), got {self.cook_subtasks}")
        check(all(0 < d < 60 for d in self.probe_shifts_deg), f"sim.probe_shifts_deg must be in (0, 60), got {self.probe_shifts_deg}")
        check(set(self.probe_axes) <= {"yaw", "pitch"}, f"sim.probe_axes must be yaw and/or pitch, got {self.probe_axes}")
        check("pitch" not in self.probe_axes or max(self.probe_shifts_deg, default=0) <= 40,
              f"sim.probe_shifts_deg must be <= 40 with a pitch axis (the over-shoulder camera would pass the "
              f"vertical), got {self.probe_shifts_deg}")
        check(not self.demo_seeds or (self.demo_seed in self.demo_seeds and len(set(self.demo_seeds)) == len(self.demo_seeds)),
              f"sim.demo_seeds must be distinct and include demo_seed {self.demo_seed}, got {list(self.demo_seeds)}")
        check(1 <= self.jpeg_quality <= 100, f"sim.jpeg_quality must be in [1, 100], got {self.jpeg_quality}")


def play_name(seed: int, i: int) -> str:
    return f"play_s{seed}_e{i:05d}.mcap"


def demo_name(task: str, seed: int, shift_deg: float = 0.0, axis: str = "yaw", ood: int = 0,
              n_subtasks: int | None = None) -> str:
    tag = f"_n{n_subtasks}" if n_subtasks is not None else ""
    tag += f"_{axis}{shift_deg:g}" if shift_deg else ""
    tag += ("_ood" if int(ood) == 1 else f"_ood{int(ood)}") if ood else ""
    return f"hand_{task}{tag}_s{seed}.mcap"


def _job(kind: str, kwargs: dict[str, Any], path: str, jpeg_quality: int) -> dict[str, Any]:
    """Worker: one episode -> one MCAP (runs in a fresh process)."""
    from pipeline.logs.write import write_mcap

    if kind == "play":
        from sim.play import play_episode

        b = play_episode(**kwargs)
    else:
        from sim.handdemo import hand_demo

        b = hand_demo(**kwargs)
    write_mcap(path, b, jpeg_quality=jpeg_quality)
    out = {"path": path, "steps": int(len(b.t_ns))}
    if "success" in b.extra:
        out["success"] = b.extra["success"]
    return out


def run_jobs(jobs: list[tuple[str, dict, Path]], n_proc: int, jpeg_quality: int,
             progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Run (kind, kwargs, path) jobs, ``n_proc`` at a time; results in job order.

    ``progress(done, total)`` is called as each job finishes (e.g. a progress bar)."""
    if not jobs:
        return []
    tick = progress or (lambda done, total: None)
    if n_proc <= 1 or len(jobs) == 1:
        out = []
        for k, kw, p in jobs:
            out.append(_job(k, kw, str(p), jpeg_quality))
            tick(len(out), len(jobs))
        return out
    with ProcessPoolExecutor(max_workers=min(n_proc, len(jobs)), mp_context=get_context("spawn")) as ex:
        futs = [ex.submit(_job, k, kw, str(p), jpeg_quality) for k, kw, p in jobs]
        for done, _ in enumerate(as_completed(futs), 1):
            tick(done, len(jobs))
        return [f.result() for f in futs]


def _check_manifest(folder: Path, content: dict[str, Any]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / MANIFEST
    if f.exists():
        old = json.loads(f.read_text())
        if old != content:
            diff = {k: (old.get(k), v) for k, v in content.items() if old.get(k) != v}
            raise ConfigError(f"{folder} holds simulated logs made with other settings {diff} (old, new). "
                              f"Fix: use another folder, or delete {folder} to regenerate")
    else:
        f.write_text(json.dumps(content, sort_keys=True, indent=1))


def plan(c: SimConfig, play_dir: Path, demo_dir: Path, probe_dir: Path) -> list[tuple[str, dict, Path]]:
    """Every (kind, kwargs, path) the config asks for, missing or not."""
    size = c.image_size
    wkw = {"world": c.world} if c.world != "kitchen" else {}  # the kitchen's jobs read as they always did
    jobs: list[tuple[str, dict, Path]] = []
    for i in range(c.episodes):
        jobs.append(("play", {"seed": c.seed * 100000 + i, "steps": c.steps_per_episode, "image_size": size,
                              **c.play_options()}, play_dir / play_name(c.seed, i)))
    s = c.demo_seed
    in_demo = c.demo_seeds or (s,)  # seeds whose standard demos and cook the demo folder holds
    for ds in in_demo:
        for t in c.demo_tasks:
            jobs.append(("hand", {"task": t, "seed": ds, "image_size": size, **wkw}, demo_dir / demo_name(t, ds)))
        if c.cook_subtasks:
            jobs.append(("hand", {"task": "cook", "seed": ds, "n_subtasks": c.cook_subtasks, "image_size": size, **wkw},
                         demo_dir / demo_name("cook", ds, n_subtasks=c.cook_subtasks)))
    for ps in c.probe_seeds or (s,):
        ood = ood_variant(ps)
        for t in c.probe_tasks:
            if t not in c.demo_tasks or ps not in in_demo:  # the unshifted reference (unless the demo folder has it)
                jobs.append(("hand", {"task": t, "seed": ps, "image_size": size, **wkw}, probe_dir / demo_name(t, ps)))
            for axis in c.probe_axes:
                for deg in c.probe_shifts_deg:
                    kw = {"task": t, "seed": ps, "camera_shift_deg": deg, "axis": axis, "image_size": size, **wkw}
                    jobs.append(("hand", kw, probe_dir / demo_name(t, ps, deg, axis)))
            if c.probe_ood:
                jobs.append(("hand", {"task": t, "seed": ps, "ood": ood, "image_size": size, **wkw},
                             probe_dir / demo_name(t, ps, ood=ood)))
        if ps not in in_demo and c.cook_subtasks:  # this seed's multi-step demo too (unless the demo folder holds it)
            kw = {"task": "cook", "seed": ps, "n_subtasks": c.cook_subtasks, "image_size": size, **wkw}
            jobs.append(("hand", kw, probe_dir / demo_name("cook", ps, n_subtasks=c.cook_subtasks)))
    return jobs


def ood_variant(seed: int) -> int:
    """The OOD look for a probe seed: 2 (the test scene) for test seeds, else 1 (the dev scene)."""
    from sim.seeds import TEST_DEMO_SEEDS

    return 2 if seed in TEST_DEMO_SEEDS else 1


def ensure_demo_data(sim_cfg: dict, play_dir: Path, demo_dir: Path | None, probe_dir: Path | None,
                     jobs: int = 2, progress: Callable[[int, int], None] | None = None) -> dict:
    """Generate the missing simulated logs; returns a summary (counts, seconds, hand-demo success).

    ``demo_dir`` / ``probe_dir`` may be None: those logs are then not generated. ``progress(done,
    total)`` is called as each missing log is written.
    """
    c: SimConfig = build(SimConfig, sim_cfg, "sim")
    dirs = {"play": Path(play_dir), "demo": Path(demo_dir) if demo_dir else None,
            "probe": Path(probe_dir) if probe_dir else None}
    wman = {"world": c.world} if c.world != "kitchen" else {}  # kitchen folders keep their manifests
    _check_manifest(dirs["play"], {"seed": c.seed, "steps_per_episode": c.steps_per_episode,
                                   "image_size": c.image_size, "jpeg_quality": c.jpeg_quality, **c.play_options()})
    for d in (dirs["demo"], dirs["probe"]):
        if d is not None:
            _check_manifest(d, {"demo_seed": c.demo_seed, "image_size": c.image_size, "jpeg_quality": c.jpeg_quality, **wman,
                                **({"demo_seeds": list(c.demo_seeds)} if c.demo_seeds and d == dirs["demo"] else {}),
                                **({"probe_seeds": list(c.probe_seeds)} if c.probe_seeds and d == dirs["probe"] else {})})
    off = Path("/nonexistent-sim-dir")
    wanted = plan(c, dirs["play"], dirs["demo"] or off, dirs["probe"] or off)
    todo = [j for j in wanted if j[2].parent != off and not j[2].exists()]
    t0 = time.time()
    results = run_jobs(todo, c.jobs or jobs, c.jpeg_quality, progress)
    summary: dict[str, Any] = {"config": asdict(c), "seconds": round(time.time() - t0, 2)}
    for role, folder in dirs.items():
        if folder is None:
            continue
        made = [r for r in results if Path(r["path"]).parent == folder]
        summary[role] = {"dir": str(folder), "logs": len(list(folder.glob("*.mcap"))), "generated": len(made),
                         "generated_steps": sum(r["steps"] for r in made)}
        if role != "play":
            summary[role]["success"] = {Path(r["path"]).name: r["success"] for r in made}
    return summary
