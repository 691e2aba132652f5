"""Run keys see exactly what matters: the selected backend's params, and model weights by content."""
from __future__ import annotations

import dataclasses
import os
import shutil
from typing import ClassVar

import pytest

from dags.graph import load_stage, nodes
from pipeline.errors import ConfigError
from pipeline.params import backend_view
from pipeline.project import load_project
from pipeline.runner import Plan, run, run_key
from pipeline.stages.point import PointParams
from stores.local import LocalStore
from tests.conftest import write_play

BASE = ["run.viz=false", "run.progress=false", "run.jobs=1", "dataset.demo=[]"]


def _plan(tmp_path, *sets: str) -> Plan:
    play = tmp_path / "play"
    if not play.exists():
        write_play(play, 1)
    cfg = load_project(None, [f"dataset.play=['{play}']", *BASE, *sets])
    return Plan(LocalStore(tmp_path / "store"), cfg, [])


def _key(plan: Plan, node: str) -> str:
    """The node's run key with fixed inputs: only the params can change it."""
    n = nodes()[node]
    stage = load_stage(n)
    return run_key(stage.name, stage.version, plan.key_params(n), {})


@pytest.mark.parametrize("node, unused, used", [
    ("point", "stages.point.prompt_play='the red cup'", "stages.point.play_tol=0.2"),  # colour selected
    ("point", "stages.point.molmo_dir='/nowhere'", "stages.point.search_frames=3"),
    ("track", "stages.track.cotracker_ckpt='/x.pth'", "stages.track.win_px=11"),  # lk selected
    ("embed", "stages.embed.image_size=448", "stages.embed.objects_effector_weight=1.0"),  # objects selected
    ("embed", "stages.embed.grid=4", "stages.embed.camera='over_shoulder'"),  # camera: shared by all
])
def test_only_the_selected_backends_params_enter_the_key(tmp_path, node, unused, used):
    base = _key(_plan(tmp_path), node)
    assert _key(_plan(tmp_path, unused), node) == base
    assert _key(_plan(tmp_path, used), node) != base


def test_editing_an_unused_backend_param_reruns_nothing(tmp_path):
    play = tmp_path / "play"
    write_play(play, 2)
    store = LocalStore(tmp_path / "store")
    cfg = lambda *s: load_project(None, [f"dataset.play=['{play}']", *BASE, *s])  # noqa: E731
    run(store, cfg(), ["point", "embed"], echo=lambda m: None)
    lines: list[str] = []
    plan = run(store, cfg("stages.point.prompt_play='a gripper'", "stages.embed.pooling='mean'"), ["point", "embed"],
               echo=lines.append)
    assert lines == []  # nothing to do: every task was found cached
    assert {o.state for outs in plan.out.values() for o in outs.values()} == {"done"}


def _weights(folder, payload: bytes):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.json").write_text('{"model_type": "dinov2"}')
    (folder / "model.safetensors").write_bytes(payload)
    return folder


def test_weights_are_keyed_by_content_not_by_path(tmp_path):
    w = _weights(tmp_path / "w" / "dinov2", b"weights v1" * 100)
    dino = ["stages.embed.backend='dinov2'"]
    first = _key(_plan(tmp_path, *dino, f"stages.embed.dinov2_dir='{w}'"), "embed")
    assert _key(_plan(tmp_path, *dino, f"stages.embed.dinov2_dir='{w}'"), "embed") == first  # cached digest
    moved = tmp_path / "elsewhere" / "dino-copy"
    moved.parent.mkdir()
    shutil.move(w, moved)
    assert _key(_plan(tmp_path, *dino, f"stages.embed.dinov2_dir='{moved}'"), "embed") == first  # moving: no-op
    st = (moved / "model.safetensors").stat()
    (moved / "model.safetensors").write_bytes(b"weights v2" * 100)  # same size, same path, new bytes
    os.utime(moved / "model.safetensors", ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert _key(_plan(tmp_path, *dino, f"stages.embed.dinov2_dir='{moved}'"), "embed") != first  # replacing: recompute


def test_molmo_and_cotracker_weights_are_digested_too(tmp_path):
    w = _weights(tmp_path / "molmo", b"m" * 10)
    ckpt = tmp_path / "ck.pth"
    ckpt.write_bytes(b"c" * 10)
    p1 = _plan(tmp_path, "stages.point.backend='molmo'", f"stages.point.molmo_dir='{w}'",
               "stages.track.backend='cotracker3'", f"stages.track.cotracker_src='{w}'",
               f"stages.track.cotracker_ckpt='{ckpt}'")
    assert p1.key_params(nodes()["point"])["molmo_dir"].startswith("sha256:")
    assert str(w) not in str(p1.key_params(nodes()["track"]))
    with pytest.raises(ConfigError, match="molmo_dir = '/no/such/dir' does not exist"):
        _plan(tmp_path, "stages.point.backend='molmo'", "stages.point.molmo_dir='/no/such/dir'").key_params(nodes()["point"])


def test_a_backend_cannot_read_another_backends_params():
    view = backend_view(PointParams(backend="fixed"))
    assert view.fixed_xy_px == (0.5, 0.5) and view.frame == -1
    with pytest.raises(AttributeError, match="read PointParams.prompt_play, which belongs to backend 'molmo'"):
        view.prompt_play


def test_the_point_stages_colour_model_reaches_embed(tmp_path):
    """[stages.point]'s effector colours are embed's too (EmbedParams.effector, FROM_STAGES): an
    override reaches the embedders and enters embed's key; the keypoint offset, which the embedders
    do not use, and the pointer's own fields do not."""
    from pipeline.tracking.effector import FIELDS

    plan = _plan(tmp_path, "stages.point.hand_rgb=[0.2, 0.3, 0.9]", "stages.point.hand_min_area_px=7")
    p = plan.params(nodes()["embed"])
    assert p["effector"]["hand_rgb"] == [0.2, 0.3, 0.9] and p["effector"]["hand_min_area_px"] == 7
    assert set(p["effector"]) == set(FIELDS) and "hand_offset_px" not in FIELDS
    base = _key(_plan(tmp_path), "embed")
    assert _key(plan, "embed") != base
    assert _key(_plan(tmp_path, "stages.point.hand_offset_px=[-1.33, -0.39]"), "embed") == base
    assert _key(_plan(tmp_path, "stages.point.search_frames=3"), "embed") == base
    assert _key(_plan(tmp_path, "stages.embed.backend='dinov2'", "stages.embed.dinov2_dir=''",
                      "stages.point.hand_rgb=[0.2, 0.3, 0.9]"), "embed") == _key(
        _plan(tmp_path, "stages.embed.backend='dinov2'", "stages.embed.dinov2_dir=''"), "embed")  # dinov2: unused
    with pytest.raises(ConfigError, match=r"\[stages.point\]'s. Fix: set them there"):
        _plan(tmp_path, "stages.embed.effector={hand_tol=0.2}").params(nodes()["embed"])



@dataclasses.dataclass(frozen=True)
class _Before:
    a: int = 1


@dataclasses.dataclass(frozen=True)
class _After:  # _Before with a field added later, whose 0 means "as before"
    a: int = 1
    b: int = 0
    KEY_NEUTRAL: ClassVar[dict] = {"b": 0}


def test_a_param_added_with_its_neutral_value_keeps_the_stored_keys():
    """``KEY_NEUTRAL``: a field added after stores existed stays out of the key while it holds the value
    that means "as before", so adding it re-runs nothing; any other value is keyed as usual."""
    from pipeline.params import key_params

    digest = lambda p: "x"  # noqa: E731
    old = run_key("s", 1, key_params(_Before, {"a": 1}, digest), {})
    assert run_key("s", 1, key_params(_After, {"a": 1, "b": 0}, digest), {}) == old
    assert run_key("s", 1, key_params(_After, {"a": 1, "b": 90}, digest), {}) != old
    assert key_params(_After, {"a": 2, "b": 0}, digest) == {"a": 2}


def test_goal_vote_keys_are_unchanged_by_cue_jpeg_off_and_moved_frac_unused(tmp_path):
    """goal_vote gained cue_jpeg (issue 26) and moved_frac (issue 27); at their neutral values its key
    is the one without the fields."""
    from pipeline.stages.goal_vote import GoalVoteParams

    plan = _plan(tmp_path)
    params = plan.key_params(nodes()["goal_vote.hand"])
    assert params.keys() == {f.name for f in dataclasses.fields(GoalVoteParams)} - {"cue_jpeg", "moved_frac"}
    assert _key(_plan(tmp_path, "stages.goal_vote.cue_jpeg=90"), "goal_vote.hand") != _key(plan, "goal_vote.hand")
    assert _key(_plan(tmp_path, "stages.goal_vote.moved_frac=0.2"), "goal_vote.hand") != _key(plan, "goal_vote.hand")
