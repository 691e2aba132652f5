"""Why the tap's retrieval lets push-rights in, and what the query's tail and the product fusion change
(issue 26, the affordances world's dev demos, seeds 1000-1002).

    .venv/bin/python experiments/diag_tap_retrieval.py [--config configs/affordances.toml] [--store .hand/store] \
        [--task tap_green_block]

Part 1, per dev demo of ``--task``: each play segment's S-DTW cost (the whole query, best warp with its
price) and its C_visual (every term the config sets), each over its mean, and its final rank, as medians
per ground-truth label, with the config's ranking switched back to the kitchen's (fusion = sum, no tail).
Part 2: precision@25 of ``retrieve.hand`` (the stage itself) for every grouped task, with the tail and
the fusion switched on one at a time.
Part 3 (``--policy``, minutes): HAND's successes with the ranking before and after, paired on the same
bases (pretrain seeds 0-2, ``[run] bases = 3``) and dev trials (10 per base and task), with Wilson intervals.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ARMS = {  # name: [stages.retrieve] overrides (configs/affordances.toml keeps the sum and no tail)
    "sum, no tail (config)": ["fusion=sum", "tail_weight=0"],
    "sum + tail": ["fusion=sum", "tail_weight=2"],
    "product, no tail": ["fusion=product", "tail_weight=0"],
    "product + tail": ["fusion=product", "tail_weight=2"],
}


def components(a, store, get) -> None:
    import numpy as np

    from pipeline.config import build
    from pipeline.retrieval.index import open_index
    from pipeline.retrieval.methods import Demo, extra_terms
    from pipeline.retrieval.resample import resample
    from pipeline.retrieval.sdtw import align_ranges
    from pipeline.retrieval.settings import RetrievalSettings
    from pipeline.retrieval.visual import sq_dists
    from pipeline.retrieval.warps import apply, strength, warp_family
    from pipeline.runner import DATASET
    from pipeline.stages.retrieve import RetrieveParams
    from experiments._dev_store import gt_label, open_plan

    sets = [*a.set, *(f"stages.retrieve.{s}" for s in ARMS["sum, no tail (config)"])]
    cfg, st, plan = open_plan(a.config, a.store, sets, ["paths", "embed", "touch", "segment", "index", "index_part", "groundtruth"])
    rp = build(RetrieveParams, {k: v for k, v in cfg.stage_params("retrieve").items()
                                if k in RetrieveParams.__dataclass_fields__}, "stages.retrieve")
    p = RetrievalSettings.of(rp)
    index = open_index(get(plan.out["index"][DATASET].output), {l: get(o.output) for l, o in plan.out["index_part"].items()})
    gts: dict = {}
    labels = []
    for s in range(index.n_segments):
        lid = index.log_ids[index.log_index[s]]
        gts.setdefault(lid, get(plan.out["groundtruth"][lid].output))
        labels.append(str(gt_label(gts[lid], int(index.bounds[s, 0]), int(index.bounds[s, 1]))))
    labels = np.array(labels)
    A = warp_family(p.warp_x_scale, p.warp_y_scale, p.warp_shear, p.warp_rot_deg)
    pen = 1.0 + p.warp_penalty * strength(A)
    rel, lo, hi = index.rs_xy, index.rs_offsets[:-1], index.rs_offsets[1:]
    print(f"Part 1: {a.task}, per play segment, medians by ground-truth label (fusion = sum, no tail; rerank {p.rerank})")
    for lid, o in sorted(plan.out["paths"].items()):
        if get(plan.out["segment"][lid].output).meta.get("task") != a.task:
            continue
        demo = Demo.of(get(o.output), get(plan.out["embed"][lid].output), get(plan.out["touch"][lid].output))
        a_, b_ = demo.windows[0]
        vc = sq_dists(demo.emb[[b_ - 1]], index.emb_last)[0]  # (S,) first_weight is 0 in the sim's configs
        for w, h, s_ in extra_terms(p, demo, index, [0]):
            vc = vc + float(np.asarray(w).reshape(-1)[0]) * sq_dists(h, s_)[0]
        dtw = np.full(index.n_segments, np.inf)
        for j in range(len(A)):
            q = resample(apply(demo.rel[0], A[j]), [0], [len(demo.rel[0])], p.resample_step)[0]
            dtw = np.minimum(dtw, align_ranges(q, rel, lo, hi, local_cost="direct")[0] * pen[j])
        final = dtw / dtw.mean() + p.rerank * vc / vc.mean()
        rank = np.empty(len(final), np.int64)
        rank[np.argsort(final, kind="stable")] = np.arange(len(final))
        print(f"\n== demo {lid[:12]}: {len(demo.rel[0])} steps, net move ({demo.rel[0].sum(0)[0]:+.2f}, {demo.rel[0].sum(0)[1]:+.2f})")
        print(f"{'label':24s} {'n':>3s} {'rank':>5s} {'S-DTW/mean':>11s} {'C_vis/mean':>11s}")
        for lab in sorted(set(labels)):
            m = labels == lab
            print(f"{lab:24s} {m.sum():3d} {np.median(rank[m]):5.0f} {np.median(dtw[m] / dtw.mean()):11.3f} "
                  f"{np.median(vc[m] / vc.mean()):11.3f}")


def precision(a, store, get) -> None:
    import numpy as np

    from pipeline.project import load_project
    from pipeline.runner import run
    from sim.tasks import GROUPED_TASKS
    from experiments._dev_store import gt_label

    print(f"\nPart 2: precision@25 of retrieve.hand, mean over the dev demos, by [stages.retrieve] arm")
    print(f"{'arm':26s} " + " ".join(f"{t[:13]:>13s}" for t in GROUPED_TASKS) + "   mean")
    gts: dict = {}
    for arm, sets in ARMS.items():
        cfg = load_project(a.config, ["run.viz=false", *a.set, *(f"stages.retrieve.{s}" for s in sets)])
        plan = run(store, cfg, ["retrieve.hand", "groundtruth"], echo=lambda m: None)
        per: dict[str, list[int]] = {}
        for lg in {x.log_id: x for x in plan.logs["demo"] + plan.logs.get("probe", [])}.values():
            r = get(plan.out["retrieve.hand"][lg.log_id].output)
            ids, li = r.meta["log_ids"], r.arrays["log_index"].astype(int)
            win = r.arrays["window"].reshape(-1, 2)
            hits = 0
            for j in np.argsort(-r.arrays["weight"], kind="stable")[:25]:
                lid = ids[li[j]]
                gts.setdefault(lid, get(plan.out["groundtruth"][lid].output))
                hits += gt_label(gts[lid], int(win[j, 0]), int(win[j, 1])) == r.meta["task"]
            per.setdefault(r.meta["task"], []).append(hits)
        row = [float(np.mean(per[t])) for t in GROUPED_TASKS]
        print(f"{arm:26s} " + " ".join(f"{v:13.1f}" for v in row) + f"   {np.mean(row):.1f}", flush=True)


def main() -> None:
    from experiments._dev_store import dev_parser

    ap = dev_parser(__doc__, "configs/affordances.toml")
    ap.add_argument("--task", default="tap_green_block")
    ap.add_argument("--policy", action="store_true", help="also part 3: HAND before and after, on 3 bases (fine-tunes and rollouts)")
    a = ap.parse_args()

    from schemas.artefact import Artefact
    from stores import open_store

    store = open_store(a.store)
    get = lambda key: Artefact.from_bytes(store.get(key))  # noqa: E731
    precision(a, store, get)  # runs the stages part 1 reads
    components(a, store, get)
    if a.policy:
        policy(a, store, get)


def policy(a, store, get) -> None:
    import numpy as np

    from pipeline.project import load_project
    from pipeline.runner import run
    from pipeline.stages.report_policy import wilson
    from sim.tasks import GROUPED_TASKS

    nodes = ["evaluate.hand", "evaluate.hand.b1", "evaluate.hand.b2"]
    print(f"\nPart 3: HAND's successes per task and base (each: its demos x 10 dev trials), pooled with its Wilson 95% interval")
    print(f"{'arm':26s} " + " ".join(f"{t[:20]:>20s}" for t in GROUPED_TASKS) + "   pooled")
    for arm in ("sum, no tail (config)", "product + tail"):
        cfg = load_project(a.config, ["run.viz=false", *a.set, "run.bases=3", *(f"stages.retrieve.{s}" for s in ARMS[arm])])
        plan = run(store, cfg, nodes, echo=lambda m: None)
        per: dict[str, list[int]] = {t: [0] * len(nodes) for t in GROUPED_TASKS}  # successes per task and base
        n: dict[str, int] = dict.fromkeys(GROUPED_TASKS, 0)  # trials per task
        for b, node in enumerate(nodes):
            for o in plan.out[node].values():
                e = get(o.output)
                per[e.meta["task"]][b] += int(np.asarray(e.arrays["success"]).sum())
                n[e.meta["task"]] += int(e.meta["trials"])
        cells = []
        for t in GROUPED_TASKS:
            lo, hi = wilson(sum(per[t]), n[t])
            cells.append(f"{'/'.join(map(str, per[t]))}={sum(per[t])}/{n[t]} {100 * lo:.0f}-{100 * hi:.0f}%")
        tot = sum(sum(v) for v in per.values())
        print(f"{arm:26s} " + " ".join(f"{c:>20s}" for c in cells) + f"   {tot}/{sum(n.values())}", flush=True)


if __name__ == "__main__":
    main()
