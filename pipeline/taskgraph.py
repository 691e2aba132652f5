"""The (node, partition) tasks of a plan, what each waits on, and which to start first.

The runner starts a task as soon as every task it reads from has ended, not when the whole node
above it has: while the base pretrains on the play logs, the other worker tracks the probe demos
and runs their retrievals. Which ready task goes first: the one with the most work downstream of it
(its descendants in this graph), so the long chain through the play logs and ``pretrain`` starts
before the probes, whose results nothing else waits on.

The dependencies mirror what ``Plan.spec`` reads, conservatively where it reads a list named only at
run time (scope ``listed``: every play partition of that node).
"""
from __future__ import annotations

from dags.nodes import PER_ROLES, Node

Task = tuple[str, str]  # (node name, partition: a log id or "dataset")


class TaskGraph:
    """Tasks in topological order, each one's upstream tasks, and its start priority."""

    def __init__(self, plan, dataset: str):
        self.nodes: dict[str, Node] = {n.name: n for n in plan.nodes}
        self.parts: dict[str, list[str]] = {n.name: plan.parts(n) for n in plan.nodes}
        role = {lid: lg.role for lid, lg in plan.by_id.items()}
        playset = set(plan.playset_ids())
        self.tasks: list[Task] = [(n.name, p) for n in plan.nodes for p in self.parts[n.name]]
        self.index = {t: i for i, t in enumerate(self.tasks)}
        self.deps: dict[Task, list[Task]] = {}
        whole: dict[tuple[str, str], list[Task]] = {}  # (upstream node, scope) -> its tasks a whole-scope input reads

        def reads(node: str, scope: str) -> list[Task]:
            if (node, scope) not in whole:
                up = self.parts[node]
                if scope == "one":
                    want = [dataset]
                elif scope == "playset":
                    want = [p for p in up if p in playset]
                elif scope == "listed":  # the play logs another input names: any play partition
                    want = [p for p in up if role.get(p) == "play"]
                else:  # every log of the scope's roles
                    want = [p for p in up if role.get(p) in PER_ROLES[scope]]
                whole[(node, scope)] = [(node, p) for p in want]
            return whole[(node, scope)]

        for node_name, part in self.tasks:
            deps: set[Task] = set()
            for inp in self.nodes[node_name].inputs:
                if inp.node == "raw":
                    continue
                if inp.scope == "same":
                    deps.update([(inp.node, part)] if part in self.parts[inp.node] else [])
                else:
                    deps.update(reads(inp.node, inp.scope))
            self.deps[(node_name, part)] = sorted(deps, key=self.index.__getitem__)
        self.children: dict[Task, list[Task]] = {t: [] for t in self.tasks}
        for t, ds in self.deps.items():
            for d in ds:
                self.children[d].append(t)
        self.downstream = self._downstream()

    def _downstream(self) -> dict[Task, int]:
        """Task -> how many tasks depend on it, directly or not (bit sets, in reverse topological order)."""
        bits: dict[Task, int] = {}
        for t in reversed(self.tasks):
            b = 0
            for c in self.children[t]:
                b |= bits[c] | (1 << self.index[c])
            bits[t] = b
        return {t: b.bit_count() for t, b in bits.items()}

    def priority(self, task: Task) -> tuple[int, int]:
        """Sort key, smallest first: most downstream work, then graph order."""
        return -self.downstream[task], self.index[task]
