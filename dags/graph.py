"""The HAND stage graph. Read top to bottom: raw logs -> per-log stages -> retrieval -> policy.

Each node names its stage module; nothing is imported until the graph is used. Variants of one
stage (``retrieve.strap``) differ only in their param overrides, so they share code and
schema but have their own run keys.
"""
from __future__ import annotations

import importlib

from dags.nodes import In, Node
from pipeline.errors import ConfigError

S = "pipeline.stages."

_PER_LOG = [
    Node("ingest", "ingest", S + "ingest", "log", (In("raw", "raw"),),
         doc="raw log -> episode (frames, joints, actions aligned to camera frames)"),
    Node("groundtruth", "groundtruth", S + "groundtruth", "log", (In("raw", "raw"),),
         doc="/sim/ topics -> ground truth; for scoring only, never a method input"),
    Node("point", "point", S + "point", "log", (In("episode", "ingest"),),
         doc="one query point on the gripper or hand at the middle frame"),
    Node("track", "track", S + "track", "log", (In("episode", "ingest"), In("point", "point")),
         doc="two-way point track from the query frame"),
    Node("segment", "segment", S + "segment", "log", (In("episode", "ingest"), In("track", "track")),
         doc="cut into sub-trajectories [start, end): play at robot pauses, hand where the hand slows"),
    Node("paths", "paths", S + "paths", "log", (In("track", "track"), In("segment", "segment")),
         doc="relative 2D paths per sub-trajectory"),
    Node("embed", "embed", S + "embed", "log", (In("episode", "ingest"),),
         doc="per-frame image embeddings"),
    Node("touch", "touch", S + "touch", "log", (In("episode", "ingest"), In("track", "track"), In("paths", "paths")),
         doc="per sub-trajectory: the colours where its effector went, read before it got there"),
    Node("goal", "goal", S + "goal", "log",
         (In("episode", "ingest"), In("track", "track"), In("paths", "paths"), In("touch", "touch")),
         doc="the goal cue a base reads: play, where each sub-trajectory's touched colour is; hand, that colour"),
]

_RETRIEVAL_INPUTS = (
    In("paths", "paths"), In("embed", "embed"), In("segment", "segment"), In("touch", "touch"),
    In("index", "index", "one"), In("parts", "index_part", "play"),
)
_RETRIEVAL = [
    Node("index_part", "index_part", S + "index", "play", (In("paths", "paths"), In("embed", "embed"), In("touch", "touch")),
         doc="one play log's share of the index (cached per log: adding a log adds one part)"),
    Node("index", "index", S + "index", "dataset", (In("parts", "index_part", "play", load=False),),
         doc="the manifest of the play logs' index parts (ids only: appending a log reads no other part)"),
    Node("retrieve.hand", "retrieve", S + "retrieve", "hand", _RETRIEVAL_INPUTS, {"method": "hand"}),
    Node("retrieve.no_vf", "retrieve", S + "retrieve", "hand", _RETRIEVAL_INPUTS, {"method": "hand_no_vf"}),
    Node("retrieve.strap", "retrieve", S + "retrieve", "hand", _RETRIEVAL_INPUTS, {"method": "strap"}),
    Node("retrieve.random", "retrieve", S + "retrieve", "hand", _RETRIEVAL_INPUTS, {"method": "random"}),
    Node("retrieve.oracle", "retrieve", S + "retrieve", "hand",
         _RETRIEVAL_INPUTS + (In("gt_play", "groundtruth", "play"), In("gt_hand", "groundtruth")),
         {"method": "oracle"}, doc="ground-truth labels; for scale only"),
]
RETRIEVAL_METHODS = ("hand", "no_vf", "strap", "random", "oracle")

_REPORTS = [
    Node("report_tracking", "report_tracking", S + "report_tracking", "dataset",
         (In("track", "track", "all"), In("segment", "segment", "all"),
          In("groundtruth", "groundtruth", "all"), In("point", "point", "all")),
         doc="track error and boundary F1 vs ground truth"),
    Node("report_retrieval", "report_retrieval", S + "report_retrieval", "dataset",
         tuple(In(f"retrieve_{m}", f"retrieve.{m}", "hand") for m in RETRIEVAL_METHODS)
         + (In("gt_play", "groundtruth", "play"), In("gt_hand", "groundtruth", "hand")),
         doc="precision@K per task and method, camera-shift and OOD tables"),
]

# Policy methods: name -> (retrieval node or None, finetune param overrides)
POLICY_METHODS: dict[str, tuple[str | None, dict]] = {
    "hand": ("retrieve.hand", {}),
    "no_vf": ("retrieve.no_vf", {}),
    "uniform": ("retrieve.hand", {"weighting": "uniform"}),  # HAND-CW
    # HAND without pretraining: the whole policy trains (~4x the cost of an adapter step), so fewer
    # steps keep its wall time near the adapters' and inside max_seconds (step-bound, reproducible)
    "scratch": ("retrieve.hand", {"from_scratch": True, "steps": 250}),
    "strap": ("retrieve.strap", {}),
}

# A fine-tune trains on the windows of one retrieval: ``trainset.<r>`` keeps only those windows and
# the play logs they come from, so a new play log that no window comes from leaves the adapter cached.
_TRAINSETS = sorted({r for r, _ in POLICY_METHODS.values() if r})

# Methods fine-tuned (and evaluated) once per fine-tune seed when ``[run] policy_seeds`` > 1 (issue 11:
# the benchmark pools >= 3 seeds); "base" and "blind" need no fine-tune and are evaluated on the same
# paired trial seeds, from the demo's task alone (``demo_task``: once per task, not per demo). So is
# "base_vote" (the base with HAND's voted cue, no adapter; whenever "hand" is built and the base reads
# the cue): once per HAND fine-tune seed, so each HAND trial has its twin. The other ablations keep one
# seed, which keeps `make demo` short.
SEEDED_METHODS = ("hand", "strap")

# Methods that read no pretrained weights (they train the whole policy; the base gives only its config
# and normaliser, the same on every base): built on base 0 only, since on bases >= 1 they would train
# the same model again and evaluate it on more trial seeds, and "pooled over bases" would be false.
BASE_FREE_METHODS = tuple(m for m, (_, p) in POLICY_METHODS.items() if p.get("from_scratch"))


def _play_inputs(params: dict, goal: bool) -> tuple[In, ...]:
    """What a fine-tune reads of the play logs its windows come from: the frames (and goal cues) where
    the encoders train (from scratch), else the frozen base's cached observation tokens (stage ``tokens``)."""
    if params.get("from_scratch") or params.get("encoder_lora"):
        return (In("episodes", "ingest", "listed", by="retrieved"),) + (
            (In("goals", "goal", "listed", by="retrieved"),) if goal else ())
    return (In("tokens", "tokens", "listed", by="retrieved"),)


def vote_node(method: str) -> str:
    """The ``goal_vote`` node whose colour a policy method's evaluation looks for: its own retrieval's."""
    return "goal_vote." + POLICY_METHODS[method][0].split(".", 1)[1]


def _seed_tag(k: int) -> str:
    return "" if k == 0 else f".s{k}"  # seed 0 keeps the historical node names (and run keys)


def _base_tag(b: int) -> str:
    return "" if b == 0 else f".b{b}"  # base 0 keeps the historical node names (and run keys)


def policy_nodes(seeds: int = 1, goal: bool = True, methods: tuple[str, ...] = (), bases: int = 1,
                 segments: bool = False) -> list[Node]:
    """Pretrain, trainset, fine-tune and evaluate nodes; fine-tune seed k of a seeded method is node
    ``finetune.<m>.s<k>``, evaluated on trial seeds shifted by ``replica = k`` (the same for every method).
    ``goal``: the base reads the goal cue (``[stages.pretrain] goal``), so pretrain, tokens, the
    fine-tunes on frames and the policy evaluations read stage ``goal`` (without it they do not, and
    the base evaluates once per task). ``methods``: the POLICY_METHODS to build (empty = all).
    ``bases`` (``[run] bases``, issue 26): pretraining seeds; base b >= 1 is node ``pretrain.b<b>``
    (pretrain seed b), and everything trained or evaluated on it repeats with the suffix ``.b<b>``, on
    its own trial seeds (``replica = b * seeds + k``), so the report pools over bases as over seeds;
    BASE_FREE_METHODS (no pretrained weights) stay on base 0.
    ``segments``: the trainsets read the listed play logs' ``segment`` (``[stages.trainset] span =
    "segment"``); without it they read the retrieval alone."""
    chosen = {m: v for m, v in POLICY_METHODS.items() if not methods or m in methods}
    g = (lambda *i: i) if goal else (lambda *i: ())  # noqa: E731  the goal edges, or none
    out = []
    for b in range(bases):
        bt = _base_tag(b)
        out += [Node("pretrain" + bt, "pretrain", S + "pretrain", "dataset",
                     (In("episodes", "ingest", "playset"), *g(In("goals", "goal", "playset"))), {"seed": b} if b else {},
                     doc="behaviour cloning on the play-set snapshot (`hand playset advance` moves it on)"),
                Node("tokens" + bt, "tokens", S + "tokens", "play",
                     (In("base", "pretrain" + bt, "one"), In("episode", "ingest"), *g(In("goal", "goal"))),
                     doc="the frozen base's observation tokens at every play frame, read by every adapter fine-tune")]
    out.append(Node("demo_task", "demo_task", S + "demo_task", "demo", (In("episode", "ingest"),),
                    doc="the demo's task and subtask count only: base and blind run once per task, not per demo"))
    out += [Node("trainset." + r.split(".", 1)[1], "trainset", S + "trainset", "demo",
                 (In("retrieved", r), *((In("segments", "segment", "listed", by="retrieved"),) if segments else ())),
                 doc="the retrieved windows a fine-tune trains on, named by play log id") for r in _TRAINSETS]
    if goal:
        out += [Node("goal_vote." + r.split(".", 1)[1], "goal_vote", S + "goal_vote", "demo",
                     (In("retrieved", r), In("own", "goal"), In("touches", "touch", "listed", by="retrieved"),
                      In("paths", "paths", "listed", by="retrieved"), In("goals", "goal", "listed", by="retrieved")),
                     doc="the demo's goal colour: what the robot touched in the retrieved play segments") for r in _TRAINSETS]
    evals = []
    for b in range(bases):
        bt = _base_tag(b)
        pre, tok = "pretrain" + bt, "tokens" + bt
        for k in range(seeds):
            t, rep = _seed_tag(k) + bt, b * seeds + k
            ev = {"replica": rep} if rep else {}
            for m, (r, p) in chosen.items():
                if (k and m not in SEEDED_METHODS) or (b and m in BASE_FREE_METHODS):
                    continue
                plays = tuple(In(i.name, tok, i.scope, by=i.by) if i.node == "tokens" else i for i in _play_inputs(p, goal))
                out.append(Node(f"finetune.{m}{t}", "finetune", S + "finetune", "demo",
                                (In("retrieved", "trainset." + r.split(".", 1)[1]), In("base", pre, "one"), *plays),
                                {**p, **({"seed": k} if k else {})}))
            evals.append(Node(f"evaluate.base{t}", "evaluate", S + "evaluate", "demo",
                              (In("base", pre, "one"), In("demo", "demo_task"), *g(In("goal", "goal"))),
                              {"policy": "base", **ev}))
            evals.append(Node(f"evaluate.blind{t}", "evaluate", S + "evaluate", "demo", (In("demo", "demo_task"),),
                              {"policy": "blind", **ev}, doc="scripted, goes to each object region's centre: chance level"))
            for m in chosen:
                if (k and m not in SEEDED_METHODS) or (b and m in BASE_FREE_METHODS):
                    continue
                vote = vote_node(m)
                evals.append(Node(f"evaluate.{m}{t}", "evaluate", S + "evaluate", "demo",
                                  (In("base", pre, "one"), In("adapter", f"finetune.{m}{t}"), In("demo", "ingest"),
                                   *g(In("goal", vote))), ev))
            if goal and "hand" in chosen:  # issue 26: what the cue does without the adapter, on HAND's trial seeds
                evals.append(Node(f"evaluate.base_vote{t}", "evaluate", S + "evaluate", "demo",
                                  (In("base", pre, "one"), In("demo", "demo_task"), In("goal", vote_node("hand"))),
                                  {"policy": "base", **ev},
                                  doc="the base with HAND's voted cue (goal_vote.hand) and no adapter: what the cue does alone"))
    out += evals
    out.append(Node("report_policy", "report_policy", S + "report_policy", "dataset",
                    tuple(In("evaluate_" + n.name.removeprefix("evaluate."), n.name, "demo") for n in evals),
                    doc="success per method and task, Wilson intervals, paired differences"))
    return out


_POLICY = policy_nodes(1)

GRAPH: tuple[Node, ...] = tuple(_PER_LOG + _RETRIEVAL + _REPORTS + _POLICY)


def graph_for(policy_seeds: int = 1, goal: bool = True, methods: tuple[str, ...] = (), bases: int = 1,
              segments: bool = False) -> tuple[Node, ...]:
    """The graph with ``policy_seeds`` fine-tune seeds per seeded method (``[run] policy_seeds``), the
    policy ``methods`` (``[run] methods``, empty = all), ``bases`` pretraining seeds (``[run] bases``),
    with or without the goal cue's edges (``[stages.pretrain] goal``) and the trainsets' segment edges
    (``[stages.trainset] span``; ``pipeline.runner.graph_of``)."""
    if policy_seeds == 1 and goal and not methods and bases == 1 and not segments:
        return GRAPH
    return tuple(_PER_LOG + _RETRIEVAL + _REPORTS + policy_nodes(policy_seeds, goal, tuple(methods), bases, segments))


def nodes(graph: tuple[Node, ...] | None = None) -> dict[str, Node]:
    out: dict[str, Node] = {}
    for n in graph or GRAPH:
        if n.name in out:
            raise ConfigError(f"duplicate node {n.name!r} in dags/graph.py")
        for i in n.inputs:
            if i.node != "raw" and i.node not in out:
                raise ConfigError(f"node {n.name!r} input {i.name!r} names {i.node!r}, not defined above it")
        out[n.name] = n
    return out


def load_stage(node: Node):
    """Import the node's stage module and return the registered Stage."""
    return stage_from(node.module, node.stage)


def stage_from(module: str, stage: str):
    from pipeline.stage import STAGES

    if stage not in STAGES:
        importlib.import_module(module)
    return STAGES.get(stage)


def closure(targets: list[str], graph: tuple[Node, ...] | None = None) -> list[Node]:
    """Targets plus all their ancestors, in graph (topological) order. Empty = everything."""
    graph = graph or GRAPH
    all_nodes = nodes(graph)
    if not targets:
        return list(graph)
    want: set[str] = set()
    stack = []
    for t in targets:
        matched = [n for n in all_nodes if n == t or n.startswith(t + ".")]
        if not matched:
            raise ConfigError(f"unknown target {t!r}; targets: {', '.join(all_nodes)}")
        stack.extend(matched)
    while stack:
        name = stack.pop()
        if name in want:
            continue
        want.add(name)
        stack.extend(i.node for i in all_nodes[name].inputs if i.node != "raw")
    return [n for n in graph if n.name in want]
