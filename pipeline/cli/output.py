"""What the CLI shows while it works: progress bars on a terminal, one line per stage otherwise.

Bars go to stderr and only when stderr is a terminal, so logs and pipes get plain lines (the
runner's one line per stage). Training loops draw their step bar when their task says so: the
runner sets ``TaskSpec.progress`` (``pipeline.runner.step_bars``) and the stage hands it to
``pipeline/policy/train.py`` (``pipeline.stage.TaskContext``); tasks run in pool workers keep quiet.
"""
from __future__ import annotations

import sys
from typing import Any, Callable


def on_terminal() -> bool:
    return sys.stderr.isatty()


def job_bar(desc: str, unit: str, enabled: bool = True) -> Callable[[int, int], None] | None:
    """A ``(done, total)`` callback drawing one tqdm bar on a terminal; None elsewhere."""
    if not (enabled and on_terminal()):
        return None
    state: dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        from tqdm import tqdm

        if "bar" not in state:
            state["bar"] = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False)
        state["bar"].n = done
        state["bar"].refresh()
        if done >= total:
            state.pop("bar").close()

    return update


def sim_table(summary: dict[str, Any]) -> str:
    """The simulated-data summary (``sim.dataset.ensure_demo_data``) as a short table."""
    rows = [("role", "folder", "logs", "new", "new steps", "tasks done")]
    for role in ("play", "demo", "probe"):
        s = summary.get(role)
        if not s:
            continue
        done = "-"
        if role != "play" and s.get("success"):  # per new demo {subtask: ok}: a demo is done if all are
            ok = sum(all(v.values()) if isinstance(v, dict) else bool(v) for v in s["success"].values())
            done = f"{ok}/{len(s['success'])}"
        rows.append((role, s["dir"], str(s["logs"]), str(s["generated"]), str(s["generated_steps"]), done))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    fmt = "  ".join(f"{{:{'<' if i < 2 else '>'}{w}}}" for i, w in enumerate(widths))
    return "\n".join(fmt.format(*r) for r in rows)
