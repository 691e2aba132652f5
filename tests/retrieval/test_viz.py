"""The Rerun recorders of index, index_part, retrieve and report_retrieval produce recordings."""
from __future__ import annotations

import numpy as np

from pipeline.retrieval import synthetic as S
from pipeline.stages import index as I
from pipeline.stages import report_retrieval as RR
from pipeline.stages import retrieve as R


def test_recorders_write_rrd():
    from viz import record

    rng = np.random.default_rng(2)
    plays = {f"p{i}": S.play_log(rng, 6) for i in range(2)}
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": p[0], "embed": p[1]}) for lid, p in plays.items()}
    index = I.in_memory(parts)
    demo = S.hand_demo(rng, (1,))
    inp = {"paths": demo[0], "embed": demo[1], "segment": demo[2], "index": index, "parts": parts}
    ret = R.run(R.RetrieveParams(k=5), inp)
    rep = RR.run(RR.ReportRetrievalParams(), {"retrieve_hand": {"h": ret}, "gt_play": {lid: p[3] for lid, p in plays.items()},
                                              "gt_hand": {"h": demo[3]}})
    for stage, params, inputs, out in (("index_part", I.IndexPartParams(), {}, parts["p0"]),
                                       ("index", I.IndexParams(), {}, index),
                                       ("retrieve", R.RetrieveParams(k=5), inp, ret),
                                       ("report_retrieval", RR.ReportRetrievalParams(), {}, rep)):
        rrd = record(stage, params, inputs, out, title="t")
        assert rrd and rrd[:4] == b"RRF2", stage  # Rerun's file magic
