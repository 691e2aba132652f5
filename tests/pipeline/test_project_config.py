"""Which config `hand` reads (--config, HAND_CONFIG, hand.toml upwards, configs/demo.toml, built-in
defaults), the line it says on stderr, and configs that extend one another."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from pipeline.config import load_config_file
from pipeline.errors import ConfigError
from pipeline.project import ProjectConfig, find_config, load_project
from tests.conftest import write_play


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_nothing_found_gives_the_built_in_defaults(tmp_path):
    src = find_config(None, {}, tmp_path / "x")
    assert src.path is None and src.root == "."
    assert src.describe(tmp_path) == "config: built-in defaults (no hand.toml or configs/demo.toml here)"
    assert load_project(src.path) == ProjectConfig()


def test_configs_demo_toml_is_the_default_and_hand_toml_beats_it(tmp_path):
    demo = _write(tmp_path / "configs" / "demo.toml", "[run]\njobs = 3\n")
    src = find_config(None, {}, tmp_path)
    assert (src.path, src.why, src.root) == (Path("configs/demo.toml"), "default", ".")
    assert src.describe(tmp_path) == "config: configs/demo.toml (default)"
    _write(tmp_path / "hand.toml", "[run]\njobs = 4\n")
    src = find_config(None, {}, tmp_path)
    assert (src.path, src.why, src.root) == (tmp_path / "hand.toml", "found", ".")
    assert src.describe(tmp_path) == "config: hand.toml (found)"
    # configs/demo.toml counts in the working directory only, not in a parent
    assert find_config(None, {}, tmp_path / "configs").path == tmp_path / "hand.toml"
    (tmp_path / "hand.toml").unlink()
    assert find_config(None, {}, tmp_path / "configs").path is None
    assert demo.is_file()


def test_hand_toml_is_found_in_the_nearest_parent_which_becomes_the_root(tmp_path):
    _write(tmp_path / "hand.toml", "")
    _write(tmp_path / "a" / "hand.toml", "")
    deep = tmp_path / "a" / "b" / "c"
    deep.mkdir(parents=True)
    src = find_config(None, {}, deep)
    assert src.path == tmp_path / "a" / "hand.toml" and src.root == str(tmp_path / "a")
    assert src.describe(deep) == f"config: {tmp_path / 'a' / 'hand.toml'} (found)"
    assert load_project(src.path, root=src.root).resolve("data/play") == tmp_path / "a" / "data" / "play"


def test_flag_beats_env_beats_files_and_none_means_built_in(tmp_path):
    _write(tmp_path / "hand.toml", "")
    env = {"HAND_CONFIG": "env.toml"}
    assert (find_config("flag.toml", env, tmp_path).path, find_config("flag.toml", env, tmp_path).why) == \
        (Path("flag.toml"), "--config")
    assert (find_config(None, env, tmp_path).path, find_config(None, env, tmp_path).why) == (Path("env.toml"), "HAND_CONFIG")
    for flag, e, said in (("none", env, "--config none"), (None, {"HAND_CONFIG": "none"}, "HAND_CONFIG none")):
        src = find_config(flag, e, tmp_path)
        assert src.path is None and src.describe(tmp_path) == f"config: built-in defaults ({said})"


def _project(root: Path) -> None:
    write_play(root / "play", 1)
    _write(root / "hand.toml", '[dataset]\nplay = ["play"]\ndemo = []\n[run]\nprogress = false\nviz = false\n')


def test_cli_says_which_config_on_stderr_and_keeps_json_stdout_clean(tmp_path, monkeypatch, capsys):
    from pipeline.cli.main import main

    _project(tmp_path)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("HAND_CONFIG")
    monkeypatch.delenv("HAND_STORE", raising=False)
    assert main(["status", "--json", "ingest"]) == 0
    out, err = capsys.readouterr()
    assert err.splitlines() == ["config: hand.toml (found)"]
    assert [k.split("@")[0] for k in json.loads(out)["ingest"]] == ["play_000.mcap"]
    assert (tmp_path / ".hand" / "store").is_dir()


def test_cli_in_a_subfolder_uses_the_project_root_for_paths_and_store(tmp_path, monkeypatch, capsys):
    from pipeline.cli.main import main

    _project(tmp_path)
    sub = tmp_path / "notes" / "today"
    sub.mkdir(parents=True)
    monkeypatch.chdir(sub)
    monkeypatch.delenv("HAND_CONFIG")
    monkeypatch.delenv("HAND_STORE", raising=False)
    assert main(["run", "ingest"]) == 0
    assert capsys.readouterr().err.splitlines()[0] == f"config: {tmp_path / 'hand.toml'} (found)"
    assert (tmp_path / ".hand" / "store" / "records").is_dir() and not (sub / ".hand").exists()
    assert main(["status", "--json", "ingest"]) == 0
    assert {v["state"] for v in json.loads(capsys.readouterr().out)["ingest"].values()} == {"done"}


def test_extends_chain_deep_merges_relative_to_each_file(tmp_path):
    _write(tmp_path / "base" / "root.toml", '[dataset]\nplay = ["p"]\ndemo = ["d"]\n'
           "[stages.retrieve]\nk = 10\nm = 50\n[run]\njobs = 1\n")
    _write(tmp_path / "base" / "mid.toml", 'extends = "root.toml"\n[stages.retrieve]\nm = 60\n[run]\njobs = 3\n')
    top = _write(tmp_path / "proj" / "top.toml", 'extends = "../base/mid.toml"\n[dataset]\ndemo = ["e"]\n')
    assert load_config_file(top) == {"dataset": {"play": ["p"], "demo": ["e"]},
                                     "stages": {"retrieve": {"k": 10, "m": 60}}, "run": {"jobs": 3}}
    cfg = load_project(top)
    assert cfg.dataset.play == ("p",) and cfg.run.jobs == 3 and cfg.stages["retrieve"] == {"k": 10, "m": 60}


def test_extends_cycle_missing_file_and_bad_value_are_clear_errors(tmp_path):
    a = _write(tmp_path / "a.toml", 'extends = "b.toml"\n')
    _write(tmp_path / "b.toml", 'extends = "a.toml"\n')
    with pytest.raises(ConfigError, match=r"b\.toml: extends cycle .*a\.toml -> .*b\.toml -> .*a\.toml"):
        load_project(a)
    _write(tmp_path / "self.toml", 'extends = "self.toml"\n')
    with pytest.raises(ConfigError, match="extends cycle"):
        load_project(tmp_path / "self.toml")
    gone = _write(tmp_path / "c.toml", 'extends = "nope.toml"\n')
    with pytest.raises(ConfigError, match=rf"{gone}: extends 'nope.toml', but {tmp_path / 'nope.toml'} does not exist"):
        load_project(gone)
    bad = _write(tmp_path / "d.toml", "extends = 3\n")
    with pytest.raises(ConfigError, match=r"d\.toml: extends must be a file name"):
        load_project(bad)


def test_unknown_keys_are_still_rejected_through_extends(tmp_path):
    _write(tmp_path / "base.toml", "[datasett]\nplay = ['x']\n")
    top = _write(tmp_path / "top.toml", 'extends = "base.toml"\n[run]\njobs = 2\n')
    with pytest.raises(ConfigError, match=r"top\.toml: unknown key\(s\) \['datasett'\]"):
        load_project(top)
    _write(tmp_path / "base.toml", "[run]\njobz = 2\n")
    with pytest.raises(ConfigError, match="jobz"):
        load_project(top)
