"""The typed seam between the retrieve stage and the methods: settings built from the params, validated."""
from __future__ import annotations

import dataclasses

import pytest

from pipeline.errors import ConfigError
from pipeline.retrieval.settings import GroundTruth, RetrievalSettings
from pipeline.stages.retrieve import RetrieveParams


def test_the_settings_are_the_params_the_methods_read():
    p = RetrieveParams(m=7, k=3, touch_weight=8.0, warp_y_scale=(0.6, 1.0), seed=4)
    s = RetrievalSettings.of(p)
    names = {f.name for f in dataclasses.fields(RetrievalSettings)}
    assert names <= {f.name for f in dataclasses.fields(RetrieveParams)}
    assert {f.name for f in dataclasses.fields(RetrieveParams)} - names == {"method", "per_query"}  # the stage's own
    assert all(getattr(s, n) == getattr(p, n) for n in names)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.k = 5  # type: ignore[misc]


@pytest.mark.parametrize("bad", [{"k": 0}, {"tip_gate": 1.5}, {"warp_x_scale": (5.0,)}, {"vf_min_gap": 1.0}])
def test_bad_settings_are_quoted(bad):
    good = dataclasses.asdict(RetrievalSettings.of(RetrieveParams()))
    with pytest.raises(ConfigError, match=next(iter(bad))):
        RetrievalSettings(**{**good, **bad})
    with pytest.raises(ConfigError, match=next(iter(bad))):  # and so do the stage's params
        RetrieveParams(**bad)


def test_the_oracle_without_ground_truth_says_how_to_fix_it():
    from pipeline.retrieval.methods import METHODS

    with pytest.raises(Exception, match="the oracle needs ground truth"):
        METHODS.get("oracle")(RetrievalSettings.of(RetrieveParams()), None, None, GroundTruth())
