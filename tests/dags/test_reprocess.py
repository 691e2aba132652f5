"""One new play log re-runs that log's stages, the index, retrievals and reports; never pretraining."""
from __future__ import annotations

from pipeline import playset
from pipeline.runner import failed, run
from stores.local import LocalStore
from tests.conftest import write_play
from tests.schemas.world import make_world


def _ran(plan) -> dict[str, int]:
    return {n: sum(o.state == "ran" for o in outs.values()) for n, outs in plan.out.items()}


def _outputs(plan, prefix: str) -> dict[str, list]:
    return {n: [o.output for o in outs.values()] for n, outs in plan.out.items() if n.startswith(prefix)}


def test_a_new_play_log_reruns_only_its_stages_index_and_retrievals(tmp_path):
    cfg, play, _ = make_world(tmp_path)
    store = LocalStore(tmp_path / "store")
    first = run(store, cfg, [], echo=lambda m: None)
    assert failed(first) == []
    snap = playset.current(store)
    assert snap["name"] == "playset-1" and len(snap["log_ids"]) == 3  # the first run snapshots the play set
    write_play(play, 1, start=7, n_frames=30)
    second = run(store, cfg, [], echo=lambda m: None)
    assert failed(second) == []
    ran = _ran(second)
    for per_log in ("ingest", "groundtruth", "point", "track", "segment", "paths", "embed", "index_part"):
        assert ran[per_log] == 1, per_log  # only the new log
    for whole in ("index", "report_tracking", "report_retrieval"):
        assert ran[whole] == 1
    assert all(ran[n] == 1 for n in ran if n.startswith("retrieve."))
    assert ran["pretrain"] == 0 and ran["evaluate.base"] == 0  # the snapshot did not move
    before, after = _outputs(first, "trainset."), _outputs(second, "trainset.")
    for m, r in (("hand", "hand"), ("no_vf", "no_vf"), ("uniform", "hand"), ("scratch", "hand"), ("strap", "strap")):
        changed = before[f"trainset.{r}"] != after[f"trainset.{r}"]
        assert ran[f"finetune.{m}"] == int(changed) and ran[f"evaluate.{m}"] <= int(changed), m
    assert playset.current(store)["log_ids"] == snap["log_ids"]

    new, changed = playset.advance(store, [lg.log_id for lg in second.logs["play"]])  # `hand playset advance`
    assert changed and new["name"] == "playset-2"
    third = run(store, cfg, [], echo=lambda m: None)
    ran = _ran(third)
    assert ran["pretrain"] == 1 and ran["evaluate.base"] == 1 and ran["ingest"] == 0 and ran["index"] == 0


def test_playset_command_shows_and_advances(hand, capsys):
    write_play(hand.play, 2)
    assert hand("playset") == 0
    assert "no play-set snapshot yet; the next `hand run` snapshots the 2 play logs found" in capsys.readouterr().out
    assert hand("playset", "advance") == 0
    assert "play set advanced to playset-1 (2 logs)" in capsys.readouterr().out
    write_play(hand.play, 1, start=5)
    assert hand("playset") == 0
    out = capsys.readouterr().out
    assert "current: playset-1 (2 logs)" in out and "1 play log(s) not in it" in out
    assert hand("playset", "advance") == 0 and "advanced to playset-2 (3 logs)" in capsys.readouterr().out
    assert hand("playset", "advance") == 0 and "unchanged: playset-2" in capsys.readouterr().out
