"""Dagster definitions generated from the graph: partitions, sensor, schedule, in-process runs."""
from __future__ import annotations

import dagster as dg

from dags import graph as real_graph
from dags.dagster_defs import HandResource, asset_key, build_definitions, per_log_nodes
from pipeline import toy_stages
from stores import open_store
from tests.distributed.conftest import write_logs


def _setup(tmp_path, n_logs=2):
    play = tmp_path / "play"
    write_logs(play, n_logs)
    config = tmp_path / "hand.toml"
    config.write_text(f'[dataset]\nplay = ["{play}"]\ndemo = []\n[run]\nviz = false\nprogress = false\n')
    store = str(tmp_path / "store")
    defs = build_definitions(toy_stages.GRAPH, store=store, config=str(config), cron="0 4 * * 1")
    return play, store, defs, HandResource(store=store, config=str(config))


def _evaluate(defs, instance, hand):
    """One sensor tick, applying its partition requests as the Dagster daemon would."""
    ctx = dg.build_sensor_context(instance=instance, resources={"hand": hand})
    result = defs.resolve_sensor_def("new_raw_logs")(ctx)
    if isinstance(result, dg.SensorResult):
        for req in result.dynamic_partitions_requests or []:
            instance.add_dynamic_partitions(req.partitions_def_name, list(req.partition_keys))
        return result.run_requests or []
    return []


def test_generated_from_the_graph():
    per_log = per_log_nodes(real_graph.GRAPH)
    assert {"ingest", "groundtruth", "point", "track", "segment", "paths", "embed", "touch"} <= per_log
    assert not per_log & {"index", "retrieve.hand", "pretrain", "finetune.hand", "report_retrieval"}
    defs = build_definitions(real_graph.GRAPH, store="/nonexistent", config="")
    keys = {k.to_user_string() for k in defs.resolve_asset_graph().get_all_asset_keys()}
    assert keys == {"/".join(n.name.split(".")) for n in real_graph.GRAPH}
    deps = defs.resolve_asset_graph().get(asset_key("retrieve.hand")).parent_keys
    assert deps == {asset_key(n) for n in ("paths", "embed", "segment", "touch", "index", "index_part")}


def test_sensor_requests_exactly_the_new_log_and_partition_materialises(tmp_path, monkeypatch):
    counter = tmp_path / "counter.txt"
    monkeypatch.setenv("HAND_TOY_COUNTER", str(counter))
    play, store, defs, hand = _setup(tmp_path)
    instance = dg.DagsterInstance.ephemeral()
    first = _evaluate(defs, instance, hand)
    assert len(first) == 2 and all(r.run_key == r.partition_key and len(r.run_key) == 64 for r in first)
    (new_path,) = write_logs(play, 1, start=7)
    second = _evaluate(defs, instance, hand)
    from stores.base import sha256_hex

    new_id = sha256_hex(new_path.read_bytes())
    assert [(r.run_key, r.partition_key) for r in second] == [(new_id, new_id)]
    assert second[0].tags["hand/log"] == new_path.name
    assert defs.resolve_sensor_def("new_raw_logs").job_name == "process_log"
    assert _evaluate(defs, instance, hand) == []  # nothing new: nothing requested

    res = dg.materialize(defs.assets, selection=[asset_key("read")], partition_key=new_id, instance=instance,
                         resources={"hand": hand})
    assert res.success
    assert counter.read_text().split() == ["toy_read"]  # that one log, nothing else
    st = open_store(store)
    key = st.get_ref(f"read/{new_id}")
    assert st.get_record(key)["log"] == new_id
    mat = res.asset_materializations_for_node("read")[0]
    assert mat.partition == new_id and mat.metadata["run_key"].value == key


def test_schedule_reprocesses_everything(tmp_path, monkeypatch):
    counter = tmp_path / "counter.txt"
    monkeypatch.setenv("HAND_TOY_COUNTER", str(counter))
    _, store, defs, hand = _setup(tmp_path, n_logs=3)
    sched = defs.resolve_schedule_def("reprocess_all_schedule")
    assert sched.cron_schedule == "0 4 * * 1" and sched.job_name == "reprocess_all"
    instance = dg.DagsterInstance.ephemeral()
    job = defs.resolve_job_def("reprocess_all")
    assert job.execute_in_process(instance=instance).success
    assert sorted(counter.read_text().split()) == ["toy_read"] * 3 + ["toy_sum"]
    assert job.execute_in_process(instance=instance).success  # cached: nothing runs again
    assert len(counter.read_text().split()) == 4
    assert open_store(store).get_ref("total/dataset")


def test_bad_log_fails_its_partition_and_is_quarantined_downstream(tmp_path):
    play, _, defs, hand = _setup(tmp_path, n_logs=1)
    bad = play / "bad.mcap"
    bad.write_bytes(b"BAD log")
    instance = dg.DagsterInstance.ephemeral()
    whole = dg.materialize(defs.assets, selection=[asset_key("total")], instance=instance, resources={"hand": hand})
    meta = whole.asset_materializations_for_node("total")[0].metadata
    assert meta["quarantined"].value == [f"read bad.mcap@{_id(bad)[:8]}"]  # the good log still counts
    instance.add_dynamic_partitions("raw_logs", [_id(bad)])
    one = dg.materialize(defs.assets, selection=[asset_key("read")], partition_key=_id(bad), instance=instance,
                         resources={"hand": hand}, raise_on_error=False)
    assert not one.success


def _id(path) -> str:
    from stores.base import sha256_hex

    return sha256_hex(path.read_bytes())
