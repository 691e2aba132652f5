"""Typed configs and registries: bad values and unknown keys are errors that quote the value."""
from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from pipeline.config import build, check, parse_set, to_dict
from pipeline.errors import ConfigError, RegistryError
from pipeline.project import load_project
from pipeline.registry import Registry


@dataclass(frozen=True)
class Inner:
    k: int = 25


@dataclass(frozen=True)
class P:
    eps: float = 0.5
    name: str = "a"
    sizes: tuple[int, ...] = (1, 2)
    inner: Inner = field(default_factory=Inner)
    opt: int | None = None

    def __post_init__(self):
        check(self.eps > 0, f"eps must be > 0, got {self.eps}")


def test_build_coerces_and_validates():
    p = build(P, {"eps": 2, "sizes": [3, 4], "inner": {"k": 10}, "opt": 3})
    assert p == P(eps=2.0, sizes=(3, 4), inner=Inner(10), opt=3)
    assert isinstance(p.eps, float)
    assert to_dict(p) == {"eps": 2.0, "name": "a", "sizes": [3, 4], "inner": {"k": 10}, "opt": 3}


def test_bad_value_is_quoted():
    with pytest.raises(ConfigError, match=r"eps must be > 0, got -1.0"):
        build(P, {"eps": -1})


def test_unknown_key_lists_valid_keys():
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['epsilon'\].*valid keys"):
        build(P, {"epsilon": 1})


def test_wrong_type():
    with pytest.raises(ConfigError, match="must be an integer"):
        build(P, {"inner": {"k": "many"}})
    with pytest.raises(ConfigError, match="must be a number"):
        build(P, {"eps": True})


def test_parse_set_nested_and_typed():
    assert parse_set(["stages.retrieve.k=10", "dataset.play=['a','b']", "run.viz=false", "x.s=hello"]) == {
        "stages": {"retrieve": {"k": 10}}, "dataset": {"play": ["a", "b"]}, "run": {"viz": False},
        "x": {"s": "hello"},
    }
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_set(["novalue"])


def test_project_config_rejects_unknown_section(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[datasett]\nplay = ['x']\n")
    with pytest.raises(ConfigError, match="datasett"):
        load_project(str(f))
    f.write_text("[run]\njobs = 0\n")
    with pytest.raises(ConfigError, match="run.jobs must be >= 1, got 0"):
        load_project(str(f))


def test_registry_duplicate_and_unknown():
    r: Registry[int] = Registry("tracker")
    r.add("lk", 1)
    with pytest.raises(RegistryError, match="duplicate tracker name 'lk'"):
        r.add("lk", 2)
    with pytest.raises(RegistryError, match=r"unknown tracker 'cotracker'; known: lk"):
        r.get("cotracker")
    assert r.get("lk") == 1 and r.names() == ["lk"]
