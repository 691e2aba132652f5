"""Per-log stage throughput: the local process pool vs a 2-worker Dask LocalCluster, same 100 logs.

    .venv/bin/python bench/bench_dask.py [--logs 100] [--node ingest] [--frames 120] [--size 160] [--smoke]

Prints, for each executor, logs/s over the same task specs (a fresh store each round, executors
warmed up first, so pool/cluster start-up is reported apart; rounds alternate local and dask and
the median round counts), the ratio dask/local, and the overhead per task Dask adds over the
local pool: ``(wall_dask - wall_local) * workers / N`` on trivial tasks (a toy stage on a few-byte
log, store on tmpfs) where scheduling and bookkeeping are all there is, fastest of 5 rounds
(load from other processes only adds to it); inline shown for scale.
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from dags.graph import GRAPH, closure  # noqa: E402
from pipeline.executors import LocalExecutor, make_executor  # noqa: E402
from pipeline.project import load_project  # noqa: E402
from pipeline.runner import Plan, run  # noqa: E402
from pipeline.task import execute  # noqa: E402
from stores import open_store  # noqa: E402


def _cfg(play: Path):
    return load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false"])


def _specs(store, cfg, node_name: str, graph) -> list:
    """Bring the node's upstream up to date (untimed), then the node's task specs."""
    up = [n.name for n in closure([node_name], graph) if n.name != node_name]
    if up:
        run(store, cfg, up, executor=LocalExecutor(jobs=2), echo=lambda m: None, graph=graph)
    plan = Plan(store, cfg, [node_name], graph)
    todo = []
    for n in plan.nodes:  # outcomes of the upstream nodes let the target's specs be built
        plan.out[n.name] = {}
        for part in plan.parts(n):
            spec, oc = plan.spec(n, part)
            rec = store.get_record(spec.key) if spec else None
            if rec:
                oc.state, oc.output = "done", rec["objects"]["output"]
            elif spec and n.name == node_name:
                todo.append(spec)
            plan.out[n.name][part] = oc
    return todo


def _timed(ex, store_url: str, specs: list[dict]) -> tuple[float, float]:
    """(wall s, sum of in-task seconds) for one executor over specs."""
    t0 = time.perf_counter()
    results = [r for _, r in ex.map(store_url, specs)]
    wall = time.perf_counter() - t0
    bad = [r for r in results if r["status"] == "failed"]
    if bad:
        raise SystemExit(f"bench task failed: {bad[0]['error']}")
    return wall, sum(r["seconds"] for r in results)


class Inline:
    """The baseline: tasks run one after another in this process."""

    def map(self, store_url: str, specs: list[dict]):
        for s in specs:
            yield s, execute(store_url, s)

    def close(self) -> None:
        pass


def measure(executors: dict, work: Path, play: Path, node: str, graph, repeat: int, pick: str = "median") -> dict:
    """Per executor: the median (or fastest) of ``repeat`` rounds; executors alternate within a round."""
    cfg = _cfg(play)
    rounds: dict[str, list[dict]] = {name: [] for name in executors}
    for name, ex in executors.items():  # warm up: start workers, import the stage
        warm = open_store(str(work / f"warm_{name}"))
        t0 = time.perf_counter()
        _timed(ex, warm.url, _specs(warm, cfg, node, graph)[:4])
        rounds[name].append({"start_s": time.perf_counter() - t0})
    for r in range(repeat):
        for name, ex in executors.items():
            store = open_store(str(work / f"store_{name}_{r}"))
            specs = _specs(store, cfg, node, graph)
            wall, busy = _timed(ex, store.url, specs)
            rounds[name].append({"n": len(specs), "wall_s": wall, "task_s": busy})
    out = {}
    for name, rs in rounds.items():
        ranked = sorted(rs[1:], key=lambda x: x["wall_s"])
        best = ranked[len(ranked) // 2] if pick == "median" else ranked[0]
        out[name] = {**best, "start_s": rs[0]["start_s"], "walls_s": [round(x["wall_s"], 3) for x in rs[1:]]}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--logs", type=int, default=100)
    ap.add_argument("--node", default="ingest", help="a per-log node of dags/graph.py (default ingest)")
    ap.add_argument("--frames", type=int, default=120, help="frames per synthetic play log")
    ap.add_argument("--size", type=int, default=160, help="synthetic frame width = height, px")
    ap.add_argument("--trivial", type=int, default=200, help="trivial tasks for the overhead figure")
    ap.add_argument("--repeat", type=int, default=3, help="rounds; the median round is reported")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (tests/bench/test_smoke.py)")
    args = ap.parse_args()
    if args.smoke:
        args.logs, args.frames, args.size, args.trivial, args.repeat = 4, 4, 32, 10, 1
    trivial_rounds = 1 if args.smoke else max(args.repeat, 5)
    from pipeline.logs.synthetic import write_dataset
    from pipeline import toy_stages

    work = Path(tempfile.mkdtemp(prefix="bench_dask."))
    try:
        t0 = time.perf_counter()
        write_dataset(work / "raw", n_play=args.logs, n_hand=0, n_frames=args.frames, width=args.size, height=args.size)
        print(f"wrote {args.logs} synthetic play logs ({args.frames} frames, {args.size}x{args.size}) "
              f"in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        tiny = work / "tiny"
        tiny.mkdir()
        for i in range(args.trivial):
            (tiny / f"t{i:04d}.mcap").write_bytes(f"{i}".encode())
        executors = {"local": LocalExecutor(jobs=2), "dask": make_executor("dask", jobs=2, scheduler="local")}
        try:
            stage = measure(executors, work, work / "raw" / "play", args.node, GRAPH, args.repeat)
            # trivial tasks write to tmpfs where there is one, so fsync does not drown the overhead
            shm = Path("/dev/shm") if Path("/dev/shm").is_dir() else work
            tiny_stores = Path(tempfile.mkdtemp(prefix="bench_dask.", dir=shm))
            try:
                # the fastest round: other processes on the machine only ever add to an overhead
                trivial = measure({"inline": Inline(), **executors}, tiny_stores, tiny, "read", toy_stages.GRAPH,
                                  trivial_rounds, pick="fastest")
            finally:
                shutil.rmtree(tiny_stores, ignore_errors=True)
        finally:
            for ex in executors.values():
                ex.close()
        inline_per_task = trivial.pop("inline")["wall_s"] / args.trivial
    finally:
        shutil.rmtree(work, ignore_errors=True)

    thr = {k: v["n"] / v["wall_s"] for k, v in stage.items()}
    cost = {k: v["wall_s"] * 2 / v["n"] for k, v in trivial.items()}  # worker-seconds per trivial task
    fig = {
        "node": args.node, "logs": args.logs, "workers": 2,
        "throughput_logs_s": thr, "ratio_dask_over_local": thr["dask"] / thr["local"],
        "mean_task_s": {k: v["task_s"] / v["n"] for k, v in stage.items()},
        "start_s": {k: v["start_s"] for k, v in stage.items()},
        "rounds_wall_s": {k: v["walls_s"] for k, v in stage.items()},
        "inline_ms_per_trivial_task": inline_per_task * 1e3,
        "worker_ms_per_trivial_task": {k: v * 1e3 for k, v in cost.items()},
        "dask_adds_ms_per_task_vs_local_pool": (cost["dask"] - cost["local"]) * 1e3,
    }
    if args.json:
        print(json.dumps(fig, indent=1))
        return 0
    print(f"{args.node} over {args.logs} logs, 2 workers each, median of {args.repeat} rounds:")
    for k in ("local", "dask"):
        print(f"  {k:<6} {thr[k]:7.2f} logs/s  (mean task {fig['mean_task_s'][k] * 1e3:6.1f} ms, "
              f"start-up {fig['start_s'][k]:.2f} s)")
    print(f"  ratio dask/local throughput: {fig['ratio_dask_over_local']:.2f}x  (round walls s: "
          f"local {fig['rounds_wall_s']['local']}, dask {fig['rounds_wall_s']['dask']})")
    print(f"per-task cost of {args.trivial} trivial tasks (worker-ms = wall x 2 / N; inline "
          f"{inline_per_task * 1e3:.2f} ms), fastest of {trivial_rounds} rounds:")
    for k in ("local", "dask"):
        print(f"  {k:<6} {fig['worker_ms_per_trivial_task'][k]:6.2f} worker-ms/task")
    print(f"  Dask adds {fig['dask_adds_ms_per_task_vs_local_pool']:.2f} ms/task over the local pool")
    return 0


if __name__ == "__main__":
    sys.exit(main())
