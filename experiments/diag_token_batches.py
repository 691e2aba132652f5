"""Which batch sizes change the base's observation tokens, and which fine-tunes that touched.

Before the `tokens` stage, a fine-tune computed its tokens from frames in batches of 512 of its
own samples, so its last batch held (samples % 512). This prints the batch sizes (1-63) whose
tokens differ in any bit from the same frames in a batch of 64, then every trainset of a store
that ran the benchmark whose last batch was that small: only those fine-tunes train on other
bits now (`experiments/benchmark_fingerprint.py` finds them as the runs' only differences).

    .venv/bin/python experiments/diag_token_batches.py --config configs/benchmark.toml --store .hand/store
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/benchmark.toml")
    ap.add_argument("--store", default=".hand/store")
    a = ap.parse_args()

    import torch

    from pipeline.policy.data import episode_samples
    from pipeline.policy.io import load_policy
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from schemas.artefact import Artefact
    from stores import open_store

    torch.set_num_threads(1)
    cfg = load_project(a.config, ["run.viz=false"])
    st = open_store(a.store)
    plan = status(st, cfg, ["trainset", "pretrain"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    model, norm = load_policy(get(plan.out["pretrain"][DATASET].output))
    c = model.cfg
    play = next(ep for _, o in sorted(plan.out["ingest"].items()) if "action" in (ep := get(o.output)).arrays)
    s = episode_samples(play, c.cameras, c.image_size, c.chunk, proprio=c.proprio_keys)
    fr, pr = torch.from_numpy(s.frames[:64]), torch.from_numpy(norm.proprio(s.proprio[:64]))
    with torch.no_grad():
        ref = model.obs_tokens(fr, pr)
        bad = [n for n in range(1, 64) if not torch.equal(model.obs_tokens(fr[:n], pr[:n]), ref[:n])]
    print(f"batch sizes whose tokens differ from a batch of 64 (1 thread): {bad}")
    small = set(bad)
    for node in sorted(n for n in plan.out if n.startswith("trainset.")):
        for lid, o in sorted(plan.out[node].items()):
            if not o.output:
                continue
            t = get(o.output)
            n = int(np.diff(t.arrays["window"], axis=1).sum())
            if n % 512 in small:
                print(f"{node} demo {lid[:12]} ({t.meta.get('task')}): {n} samples, last batch {n % 512}")


if __name__ == "__main__":
    main()
