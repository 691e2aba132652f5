"""Ground truth stays out of the method: only the oracle baseline, scoring and reports see it."""
from __future__ import annotations

from dags.graph import GRAPH, nodes
from pipeline.stage import RawLog
from schemas.contract import SIM_METADATA_NAME, SIM_PREFIX
from tests.conftest import write_hand, write_play

# The nodes allowed to have `groundtruth` upstream: the oracle baseline and the scoring reports.
MAY_SEE_GROUNDTRUTH = {"groundtruth", "retrieve.oracle", "report_tracking", "report_retrieval"}
READS_RAW_LOGS = {"ingest", "groundtruth"}  # every other node sees artefacts only


def _ancestors(name: str, by: dict) -> set[str]:
    out: set[str] = set()
    stack = [i.node for i in by[name].inputs if i.node != "raw"]
    while stack:
        n = stack.pop()
        if n not in out:
            out.add(n)
            stack.extend(i.node for i in by[n].inputs if i.node != "raw")
    return out


def test_no_method_node_has_groundtruth_upstream():
    by = nodes()
    seeing = {n.name for n in GRAPH if n.name == "groundtruth" or "groundtruth" in _ancestors(n.name, by)}
    assert seeing == MAY_SEE_GROUNDTRUTH
    oracle_users = {n.name for n in GRAPH if "retrieve.oracle" in _ancestors(n.name, by)}
    assert oracle_users <= {"report_retrieval"}  # no policy trains on oracle windows
    assert {n.name for n in GRAPH if any(i.node == "raw" for i in n.inputs)} == READS_RAW_LOGS


class Spy:
    """Wraps a LogSource: records the topics read and the metadata records looked up."""

    def __init__(self, src, seen: dict):
        self.src, self.seen = src, seen

    def __getattr__(self, name):
        return getattr(self.src, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.src.close()

    def read(self, topics):
        topics = list(topics)
        self.seen["topics"].update(topics)
        return self.src.read(topics)

    def metadata(self):
        seen = self.seen

        class Recording(dict):
            def __getitem__(self, k):
                seen["metadata"].add(k)
                return dict.__getitem__(self, k)

            def get(self, k, default=None):
                seen["metadata"].add(k)
                return dict.get(self, k, default)

        return Recording(self.src.metadata())


def _spy_run(monkeypatch, stage_module, raw: RawLog) -> dict:
    import pipeline.logs.readers as readers

    real = readers.open_log
    seen: dict = {"topics": set(), "metadata": set()}
    monkeypatch.setattr(readers, "open_log", lambda p: Spy(real(p), seen))
    mod = __import__(f"pipeline.stages.{stage_module}", fromlist=["STAGE"])
    mod.STAGE.run(mod.STAGE.params(), {"raw": raw})
    return seen


def test_ingest_never_requests_sim_topics_or_metadata(tmp_path, monkeypatch):
    (play,) = write_play(tmp_path / "play", 1)
    (hand,) = write_hand(tmp_path / "hand", 1)
    for path, kind in ((play, "play"), (hand, "hand")):
        raw = RawLog(path, "0" * 64, kind)
        method = _spy_run(monkeypatch, "ingest", raw)
        assert method["topics"] and not any(t.startswith(SIM_PREFIX) for t in method["topics"]), kind
        assert SIM_METADATA_NAME not in method["metadata"], kind
        scoring = _spy_run(monkeypatch, "groundtruth", raw)  # the spy sees /sim/ when it is read
        assert any(t.startswith(SIM_PREFIX) for t in scoring["topics"]), kind
