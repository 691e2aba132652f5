"""Rerun recording of pretraining: the loss curve and the training summary."""
from __future__ import annotations

from viz import RECORDERS


def log_training(rr, stream, output, title: str) -> None:
    train = output.meta.get("train", {})
    curve = train.get("loss_curve", [])
    every = max(1, int(train.get("steps", len(curve)) or 1) // max(1, len(curve)))
    for i, loss in enumerate(curve):
        stream.set_time("train_step", sequence=i * every)
        stream.log("train/loss", rr.Scalars(loss))
    lines = [f"# {title}", "", f"kind: {output.meta.get('kind')}"]
    lines += [f"- {k}: {v}" for k, v in train.items() if k != "loss_curve"]
    stream.log("train/summary", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN), static=True)


@RECORDERS.register("pretrain")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    log_training(rr, stream, output, "pretrain")
    return rrb.Blueprint(rrb.Horizontal(rrb.TimeSeriesView(origin=stream.path("train/loss")),
                                        rrb.TextDocumentView(origin=stream.path("train/summary"))))
