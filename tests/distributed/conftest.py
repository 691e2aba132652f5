"""Fixtures for the distributed tests: toy logs, a 2-worker Dask cluster, a loopback S3 server."""
from __future__ import annotations

import os
import uuid
from pathlib import Path

import pytest

# Fake credentials for the loopback S3 server. Set before any Dask worker is spawned, so the
# workers (which inherit this environment) can open the same s3:// store.
for k in ("AWS_PROFILE", "AWS_ENDPOINT_URL", "AWS_SESSION_TOKEN"):
    os.environ.pop(k, None)
os.environ.update(AWS_ACCESS_KEY_ID="testing", AWS_SECRET_ACCESS_KEY="testing", AWS_DEFAULT_REGION="us-east-1")


def write_logs(folder: Path, n: int, start: int = 0) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for i in range(start, start + n):
        p = folder / f"log_{i:03d}.mcap"
        p.write_bytes(f"toy log {i}\n".encode() * (i + 1))
        out.append(p)
    return out


def toy_cfg(play: Path, **stages):
    from pipeline.project import load_project

    sets = [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false"]
    sets += [f"stages.{k}={v}" for k, v in stages.items()]
    return load_project(None, sets)


def outputs(plan) -> dict[tuple[str, str], str | None]:
    """(node, part) -> output object id, from a finished plan."""
    return {(n, p): o.output for n, outs in plan.out.items() for p, o in outs.items()}


@pytest.fixture(scope="module")
def gpu_cluster():
    """Two worker processes: 'cpu' (no resources) and 'gpu' (declares GPU=1)."""
    from distributed import Client, Nanny, Scheduler, SpecCluster

    workers = {name: {"cls": Nanny, "options": {"nthreads": 1, **({"resources": {"GPU": 1}} if name == "gpu" else {})}}
               for name in ("cpu", "gpu")}
    cluster = SpecCluster(workers=workers, scheduler={"cls": Scheduler, "options": {"dashboard_address": ":0"}})
    client = Client(cluster)
    client.wait_for_workers(2, timeout=300)
    yield cluster, client
    client.close()
    cluster.close()


@pytest.fixture(scope="session")
def s3_server():
    from moto.server import ThreadedMotoServer

    server = ThreadedMotoServer(ip_address="127.0.0.1", port=0, verbose=False)
    server.start()
    host, port = server.get_host_and_port()
    yield f"http://{host}:{port}"
    server.stop()


@pytest.fixture
def s3_url(s3_server):
    """A fresh bucket on the loopback server; the store URL carries the endpoint."""
    import boto3

    bucket = f"hand-{uuid.uuid4().hex[:12]}"
    boto3.client("s3", endpoint_url=s3_server).create_bucket(Bucket=bucket)
    return f"s3://{bucket}/stores/lab?endpoint_url={s3_server}"
