"""The `hand` commands: status --json, show (lineage), watch --once, view --print."""
from __future__ import annotations

from pipeline import toy_stages as toy
from pipeline.runner import DATASET, run
from tests import waits
from tests.conftest import records, write_play
from tests.pipeline.test_runner import _toy


def test_status_json_states(hand, capsys):
    write_play(hand.play, 2)
    st = hand.status_json("ingest")["ingest"]
    assert {v["state"] for v in st.values()} == {"pending"}
    assert hand("run", "ingest") == 0
    (hand.play / "zz_bad.mcap").write_bytes(b"\x89MCAP0\r\n" + b"\0" * 10)
    assert hand("run", "ingest") == 1
    write_play(hand.play, 1, start=5)
    st = hand.status_json("ingest")["ingest"]
    got = sorted((v["state"], k.split("@")[0]) for k, v in st.items())
    assert got == [("done", "play_000.mcap"), ("done", "play_001.mcap"), ("failed", "zz_bad.mcap"),
                   ("pending", "play_005.mcap")]
    assert all(len(v["key"]) == 64 and len(v["log"]) == 64 for v in st.values())
    assert "truncated MCAP" in next(v["error"] for v in st.values() if v["state"] == "failed")
    capsys.readouterr()
    assert hand("status", "ingest") == 0
    out = capsys.readouterr().out
    assert "ingest" in out and "1 failed" in out and "zz_bad.mcap" in out


def test_show_lineage(tmp_path, monkeypatch, capsys):
    from pipeline.cli.main import main

    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=2)
    plan = run(st, cfg, [], graph=toy.GRAPH, echo=lambda m: None)
    total = plan.out["total"][DATASET]
    capsys.readouterr()
    assert main(["--store", str(st.root), "show", total.key[:10]]) == 0
    out = capsys.readouterr().out
    assert f"key      {total.key}" in out and "node     total (stage toy_sum v1)" in out
    reads = [o for o in plan.out["read"].values()]
    for o in reads:
        assert f"read v1 [{o.label}] key={o.key[:12]}" in out  # each input's record...
        assert f"raw: raw log {o.part[:12]}" in out  # ...down to the raw log hash
    rec = next(r for r in records(st.root) if r["node"] == "total")
    assert sorted(rec["raw"]) == sorted(o.part for o in reads)
    assert main(["--store", str(st.root), "show", "abc"]) != 0


def test_watch_once_processes_only_new_logs(hand, capsys):
    write_play(hand.play, 2)
    assert hand("watch", "--once", "ingest") == 0
    n = len(records(hand.store))
    write_play(hand.play, 1, start=9)
    capsys.readouterr()
    assert hand("watch", "--once", "ingest") == 0
    out = capsys.readouterr().out
    assert "ingest             ran 1, cached 2" in out
    new = records(hand.store)
    assert len(new) == n + 1 and sum("play_009" in r["label"] for r in new) == 1


def test_view_print_writes_the_recording(hand, capsys, tmp_path, monkeypatch):
    write_play(hand.play, 1)
    assert hand("run", "ingest", viz=True) == 0
    (key, info), = hand.status_json("ingest")["ingest"].items()
    capsys.readouterr()
    assert hand("view", "--print", "--out", str(tmp_path / "rec"), info["key"][:12]) == 0
    path = capsys.readouterr().out.strip()
    assert path.endswith(".rrd") and open(path, "rb").read(4) == b"RRF2"
    rec = next(r for r in records(hand.store) if r["key"] == info["key"])
    assert "recording" in rec["objects"]
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert hand("view", "--out", str(tmp_path / "rec"), info["key"][:12]) == 0  # headless: the path, no viewer
    assert capsys.readouterr().out.strip() == path


def test_topic_remap_from_config(hand, capsys, tmp_path):
    """A lab's own topic names work once the config maps roles to them; before, the log fails."""
    from pipeline.cli.main import main
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    topics = {"camera.external": "/rig/cam0/compressed", "joint_states": "/arm/joints", "action": "/arm/cmd"}
    write_mcap(hand.play / "lab.mcap", synthetic_play(n_frames=6, width=32, height=32), topics=topics)
    assert hand("run", "ingest") == 1
    assert "missing topic for role 'camera.external'" in capsys.readouterr().out
    cfg = tmp_path / "lab.toml"
    cfg.write_text("[stages.ingest]\nwidth = 32\nheight = 32\n[stages.ingest.topics]\n"
                   + "".join(f'"{k}" = "{v}"\n' for k, v in topics.items()))
    assert main(["--config", str(cfg), *hand.argv("run", "ingest")]) == 0
    rec = next(r for r in records(hand.store) if r["node"] == "ingest")
    assert rec["params"]["topics"] == topics and rec["params"]["width"] == 32


def test_watch_polls_until_interrupted(hand):
    import select
    import signal

    from tests.waits import GENEROUS_S

    def wait_for(p, text: str) -> str:
        """Read the watcher's output line by line until ``text`` shows (or it exits)."""
        seen = ""

        def shown() -> bool:
            nonlocal seen
            if select.select([p.stdout], [], [], 0.1)[0]:
                seen += p.stdout.readline()
            return text in seen or p.poll() is not None

        waits.wait_for(shown, repr(text), poll_s=0)
        assert text in seen, seen
        return seen

    write_play(hand.play, 1)
    p = hand.proc("watch", "--interval", "0.2", "ingest")
    try:
        wait_for(p, "ingest             ran 1, cached 0")
        write_play(hand.play, 1, start=5)  # lands while the watcher sleeps
        wait_for(p, "ingest             ran 1, cached 1")
        assert len(records(hand.store)) == 2
    finally:
        p.send_signal(signal.SIGINT)
        p.communicate(timeout=GENEROUS_S)
    assert p.returncode in (0, 130)
