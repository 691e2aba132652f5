"""Play data: labels, pauses between primitives (and only there), no cook chain, determinism."""
from __future__ import annotations

import numpy as np
import pytest

from sim import ACTION_DIM, JOINT_NAMES
from sim.play import completes_cook, play_episode
from sim.primitives import PLAY_LABELS
from sim.tasks import COOK_SUBTASKS

STEPS = 60


@pytest.fixture(scope="module")
def episodes():
    return [play_episode(seed, STEPS, image_size=16) for seed in (0, 1, 2, 3)]


def _runs(x: np.ndarray) -> list[tuple[int, int, int]]:
    """(value, start, end) of constant runs; end exclusive."""
    cut = np.flatnonzero(np.diff(x)) + 1
    starts, ends = np.r_[0, cut], np.r_[cut, len(x)]
    return [(int(x[s]), int(s), int(e)) for s, e in zip(starts, ends)]


def test_bundle_layout(episodes):
    b = episodes[0]
    T = STEPS
    assert b.t_ns.shape == (T,) and np.all(np.diff(b.t_ns) == 200_000_000)  # 5 Hz
    assert set(b.frames) == {"external", "over_shoulder"} and b.frames["external"].shape == (T, 16, 16, 3)
    assert b.joint_names == list(JOINT_NAMES) and b.joint_pos_rad.shape == (T, len(JOINT_NAMES))
    assert b.action.shape == (T, ACTION_DIM)
    assert b.sim_labels == list(PLAY_LABELS)
    for k in ("task_id", "primitive_index", "visible/external", "visible/over_shoulder"):
        assert b.sim[k].shape == (T, 1), k
    assert b.sim["px/external"].shape == (T, 2) and b.sim["objects"].ndim == 2
    assert b.extra["scene"] == {"camera_shift_deg": 0.0, "axis": "yaw", "ood": False, "ood_variant": 0}
    assert b.sim["visible/external"].mean() > 0.9


def test_pauses_between_primitives_only(episodes):
    for b in episodes:
        prim = b.sim["primitive_index"][:, 0].astype(int)
        task = b.sim["task_id"][:, 0].astype(int)
        assert np.array_equal(prim < 0, task < 0)
        speed = np.linalg.norm(b.joint_vel_rad_s, axis=1)  # (T,) joint speed, as the segment stage sees it
        moves = np.linalg.norm(b.action[:, :3], axis=1)  # (T,) m per step
        runs = _runs(prim)
        assert [v for v, _, _ in runs if v >= 0] == list(range(len([v for v, _, _ in runs if v >= 0])))
        for v, s, e in runs:
            if v < 0:
                assert 2 <= e - s <= 4 or e == len(prim), (s, e)  # a pause (the last may be cut short)
                assert np.all(moves[s:e] == 0)
                if e - s >= 2 and s > 0:
                    assert speed[s + 1:e].min() < 0.01, speed[s:e]  # still, one step after the stop
            else:
                assert np.all(moves[s:e] > 1e-3), (PLAY_LABELS[task[s]], moves[s:e])  # never stops inside
                assert speed[s + 1:e].min() > 0.02, (PLAY_LABELS[task[s]], speed[s:e])


def test_primitives_vary_and_include_tasks():
    names = set()
    for seed in range(6):
        b = play_episode(seed, 90, image_size=8)
        names |= {PLAY_LABELS[int(t)] for t in b.sim["task_id"][:, 0] if t >= 0}
    assert len(names) >= 6 and len(names & set(COOK_SUBTASKS)) >= 2


def test_cook_chain_is_never_completed():
    assert completes_cook(["slide_pot", "put_object_in_pot", "wander", "put_lid_on_pot"], "turn_knob")
    assert not completes_cook(["put_object_in_pot", "slide_pot", "put_lid_on_pot"], "turn_knob")
    assert not completes_cook(["slide_pot", "put_object_in_pot"], "put_lid_on_pot")


def test_same_seed_same_log_other_seed_other_log(episodes):
    a, b = episodes[1], play_episode(1, STEPS, image_size=16)
    assert np.array_equal(a.t_ns, b.t_ns) and np.array_equal(a.frames["external"], b.frames["external"])
    assert np.array_equal(a.joint_pos_rad, b.joint_pos_rad) and np.array_equal(a.action, b.action)
    assert all(np.array_equal(a.sim[k], b.sim[k]) for k in a.sim)
    assert not np.array_equal(episodes[0].sim["objects"][0], episodes[1].sim["objects"][0])


def test_rest_grip_open_starts_every_primitive_from_an_open_gripper(episodes):
    """Issue 27: with rest_grip "open" the operator opens the gripper in every pause, so a primitive
    that follows a push starts with open fingers; the default keeps the last command (every stored log)."""
    def pause_grips(b):
        prim = b.sim["primitive_index"][:, 0].astype(int)
        return [b.action[s:e, 3] for v, s, e in _runs(prim) if v < 0 and s > 0]

    kept = [g for b in episodes for g in pause_grips(b)]
    assert any(np.any(g > 0) for g in kept)  # the default: a pause after a push holds the gripper shut
    opened = [play_episode(seed, STEPS, image_size=16, rest_grip="open") for seed in (0, 1, 2, 3)]
    assert all(np.all(g < 0) for b in opened for g in pause_grips(b))
    with pytest.raises(Exception, match="rest_grip must be one of"):
        play_episode(0, 20, image_size=16, rest_grip="shut")


def test_pot_on_stove_frac_starts_episodes_where_slide_pot_ends(episodes):
    """Issue 27: ``pot_on_stove_frac`` starts that fraction of episodes with the pot on the stove, so
    cook's later subtasks are played where the slide leaves the pot. The draw has its own generator:
    an episode that keeps its pot on the counter is the default's log, and 0 changes nothing."""
    from sim import layout as L
    from sim.play import STOVE_START_STREAM
    from sim.scene import SceneOptions
    from sim.world import object_columns

    cols = object_columns(SceneOptions())
    pot_xy = [cols.index("pot.x"), cols.index("pot.y")]
    on = [play_episode(seed, STEPS, image_size=16, pot_on_stove_frac=1.0) for seed in (0, 1)]
    for b, default in zip(on, episodes):
        assert PLAY_LABELS.index("slide_pot") not in set(b.sim["task_id"][:, 0].astype(int).tolist())  # already there
        assert np.linalg.norm(b.sim["objects"][0, pot_xy] - np.asarray(L.STOVE_XY)) < 0.04  # sim.tasks.pot_on_stove
        assert np.linalg.norm(default.sim["objects"][0, pot_xy] - np.asarray(L.STOVE_XY)) > 0.1  # the counter
    kept = [s for s in (0, 1, 2, 3) if np.random.default_rng([s, STOVE_START_STREAM]).random() >= 0.5]
    assert kept, "no seed of 0-3 keeps its pot at 0.5: pick other seeds"
    for s in kept:
        b = play_episode(s, STEPS, image_size=16, pot_on_stove_frac=0.5)
        assert np.array_equal(b.sim["objects"], episodes[s].sim["objects"]) and np.array_equal(b.action, episodes[s].action)
    with pytest.raises(Exception, match="pot_on_stove_frac must be in"):
        play_episode(0, 20, image_size=16, pot_on_stove_frac=1.5)


def test_pot_spread_m_widens_plays_pot_region():
    """Issue 27: ``pot_spread_m`` widens the pot's start region in play only, so a base sees the pot in
    many places (the default's pot is always within 6 x 4 cm, and the base places by memory)."""
    from sim import layout as L
    from sim.scene import SceneOptions
    from sim.world import object_columns

    cols = object_columns(SceneOptions())
    pot_xy = [cols.index("pot.x"), cols.index("pot.y")]
    (x0, x1), (y0, y1) = L.REGIONS["pot"]
    spread = 0.06
    xy = np.array([play_episode(seed, 12, image_size=16, pot_spread_m=spread).sim["objects"][0, pot_xy] for seed in range(8)])
    assert np.all(xy[:, 0] > x0 - spread - 0.005) and np.all(xy[:, 0] < x1 + spread + 0.005)
    assert np.all(xy[:, 1] > y0 - spread - 0.005) and np.all(xy[:, 1] < y1 + spread + 0.005)
    outside = (xy[:, 0] < x0) | (xy[:, 0] > x1) | (xy[:, 1] < y0) | (xy[:, 1] > y1)
    assert outside.sum() >= 4  # most of them outside the default region (about 86% of the widened area)
    with pytest.raises(Exception, match="pot_spread_m must be in"):
        play_episode(0, 12, image_size=16, pot_spread_m=0.5)


def test_pot_colour_teal_makes_the_pot_a_colour_the_colour_bins_see():
    """Issue 27: the default pot is nearly the table's grey and outside every colour bin, so no colour
    feature locates it; ``pot_colour = "teal"`` changes its look only (same trajectories, same scene
    XML otherwise) and puts it in a bin of its own."""
    from pipeline.embedding.objects import colour_bins
    from sim.scene import SceneOptions, build_xml

    grey, teal = build_xml(SceneOptions()), build_xml(SceneOptions(pot_colour="teal"))
    assert grey != teal and grey.replace("0.45 0.47 0.52", "0.1 0.6 0.4") == teal  # the pot's geoms alone
    a, b = play_episode(3, 12, image_size=32), play_episode(3, 12, image_size=32, pot_colour="teal")
    np.testing.assert_array_equal(a.sim["objects"], b.sim["objects"])  # the same play, another look
    np.testing.assert_array_equal(a.action, b.action)
    bins = lambda bundle: set(np.unique(colour_bins(bundle.frames["external"][0])).tolist())  # noqa: E731
    assert bins(b) - bins(a), "the teal pot adds a colour bin that the grey pot's frame does not hold"
    with pytest.raises(Exception, match="unknown pot colour"):
        SceneOptions(pot_colour="pink")
