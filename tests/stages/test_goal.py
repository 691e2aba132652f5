"""goal: the cue a base reads (where the demo's touched colour is), in play, at evaluation, and learnt."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.embedding.objects import N_HUE, colour_bins
from pipeline.errors import StageError
from pipeline.policy.goal import GOAL_KEY, GoalEnv, colour_centroid, demo_colour, play_goal, with_goals
from schemas.artefact import Artefact
from pipeline.policy import synthetic as synth

SIZE = 32
GREEN, RED = (0, 200, 0), (220, 0, 0)
D0 = 2 * N_HUE + 1  # one window's bins (embedding.touch.split)
W = 4.0  # tip weight


def _bin(rgb) -> int:
    return int(colour_bins(np.full((1, 1, 3), rgb, np.uint8))[0, 0])


def _frame(blocks: dict[tuple[int, int], tuple[int, int, int]]) -> np.ndarray:
    f = np.full((SIZE, SIZE, 3), 90, np.uint8)  # grey table: no object colour
    for (x, y), rgb in blocks.items():
        f[y:y + 4, x:x + 4] = rgb
    return f


def _hist(tip_bin: int | None, wide_bin: int = 0) -> np.ndarray:
    """One sub-trajectory's touch features: a wide window on ``wide_bin``, a tip window on ``tip_bin``."""
    h = np.zeros(2 * D0, np.float32)
    h[wide_bin] = 1.0
    if tip_bin is not None:
        h[D0 + tip_bin] = np.sqrt(W)
    return h


def test_play_goal_is_the_touched_colour_in_each_sub_trajectorys_first_frame():
    t = 12
    frames = np.stack([_frame({(4, 20): GREEN, (24, 6): RED})] * t)
    frames[6:] = _frame({(10, 10): GREEN, (24, 6): RED})  # the green block moved before the 2nd sub-trajectory
    track = np.stack([np.arange(t, dtype=np.float32), np.full(t, 16.0, np.float32)], 1)  # (T, 2) px
    bounds = np.array([[1, 5], [6, 9], [9, 11]])
    hist = np.stack([_hist(_bin(GREEN)), _hist(_bin(GREEN)), _hist(None)])
    contact = np.array([[3, 3], [8, 8], [20, 4]], np.float32)
    g = play_goal(frames, track, bounds, hist, contact, (0.0, 12.8), W)
    assert g.shape == (t, 2) and g.dtype == np.float32
    np.testing.assert_allclose(g[1:5], [[6 / SIZE, 22 / SIZE]] * 4)  # green's centroid (4..7 -> 5.5 + 0.5)
    np.testing.assert_allclose(g[6:9], [[12 / SIZE, 12 / SIZE]] * 3)  # where green is in *its* first frame
    np.testing.assert_allclose(g[9:11], [[20 / SIZE, (4 + 3.2) / SIZE]] * 2)  # no tip colour: the tip point
    np.testing.assert_allclose(g[[0, 5, 11]], track[[0, 5, 11]] / SIZE)  # outside: the tracked point
    red = play_goal(frames, track, bounds, np.stack([_hist(_bin(RED))] * 3), contact, (0, 0), W)
    assert not np.allclose(red[1:5], g[1:5])  # control: another touched colour, another goal
    # a tip without colour falls back to the wide window's colour, then (no colour at all) to the tip point
    wide = play_goal(frames, track, bounds[:1], _hist(None, wide_bin=_bin(RED))[None], contact[:1], (0, 0), W)
    np.testing.assert_allclose(wide[1:5], [[26 / SIZE, 8 / SIZE]] * 4)  # red's centroid
    bare = play_goal(frames, track, bounds[:1], np.zeros((1, 2 * D0), np.float32), contact[:1], (0, 0), W)
    np.testing.assert_allclose(bare[1:5], [contact[0] / SIZE] * 4)
    # between = "next" (issue 27): a pause already points where the next sub-trajectory goes; after the last, the track
    nxt = play_goal(frames, track, bounds, hist, contact, (0.0, 12.8), W, between="next")
    np.testing.assert_allclose(nxt[0], g[1]) and np.testing.assert_allclose(nxt[5], g[6])
    np.testing.assert_allclose(nxt[11], track[11] / SIZE)
    np.testing.assert_array_equal(np.delete(nxt, [0, 5], 0), np.delete(g, [0, 5], 0))  # inside: unchanged
    with pytest.raises(StageError, match="between must be one of"):
        play_goal(frames, track, bounds, hist, contact, (0, 0), W, between="last")


def test_play_goal_place_release_points_a_pick_and_places_carry_where_the_gripper_opened():
    t = 14
    frames = np.stack([_frame({(4, 20): GREEN, (24, 6): RED})] * t)
    track = np.stack([np.arange(t, dtype=np.float32) * 2, np.full(t, 16.0, np.float32)], 1)  # (T, 2) px
    bounds = np.array([[1, 9], [9, 13]])
    hist = np.stack([_hist(_bin(GREEN)), _hist(_bin(RED))])
    contact = np.array([[6, 20], [24, 6]], np.float32)
    grip = -np.ones(t, np.float32)  # open ...
    grip[4:7] = 1.0  # ... shut at frame 4 (the grasp), open again at frame 7 (the release)
    grip[10:] = 1.0  # the second sub-trajectory shuts and never opens: not a place
    plain = play_goal(frames, track, bounds, hist, contact, (0.0, 3.2), W)
    got = play_goal(frames, track, bounds, hist, contact, (0.0, 3.2), W, grip=grip, place="release")
    np.testing.assert_array_equal(got[1:4], plain[1:4])  # before the grasp: the picked object, as before
    release_tip = (track[7] + [0.0, 3.2 * SIZE / 128]) / SIZE  # the tip point where the gripper opened
    np.testing.assert_allclose(got[4:9], [release_tip] * 5, rtol=1e-6)  # from the grasp to the end
    assert not np.allclose(plain[4:9], got[4:9])  # control: the plain cue stays on the object
    np.testing.assert_array_equal(got[9:], plain[9:])  # no release: unchanged (a pick that is held, a push)
    np.testing.assert_array_equal(got[0], plain[0])
    with pytest.raises(StageError, match="place must be one of"):
        play_goal(frames, track, bounds, hist, contact, (0, 0), W, grip=grip, place="end")
    with pytest.raises(StageError, match="reads the gripper command"):
        play_goal(frames, track, bounds, hist, contact, (0, 0), W, place="release")


def test_demo_colour_takes_the_first_tip_colour_then_the_wide_window():
    assert demo_colour(np.stack([_hist(None), _hist(_bin(RED)), _hist(_bin(GREEN))]), W) == (_bin(RED), 1)
    assert demo_colour(np.stack([_hist(None, wide_bin=_bin(GREEN))]), W) == (_bin(GREEN), 0)


def test_a_colour_of_two_objects_is_located_at_the_piece_near_the_point():
    """White is the microwave's body and the stove's knob (docs/findings/close.md): the cue "piece"
    takes the one near the point, where the centroid of all its pixels lies between the two."""
    f = _frame({(2, 2): GREEN, (24, 24): GREEN})
    f[12, 16] = GREEN  # one stray pixel: not an object
    both = colour_centroid(f, _bin(GREEN))
    np.testing.assert_allclose(both, [(16 * 4 + 16 * 26 + 16.5) / 33 / SIZE, (16 * 4 + 16 * 26 + 12.5) / 33 / SIZE],
                               rtol=1e-6)  # all 33 pixels: a point between the two blocks
    np.testing.assert_allclose(colour_centroid(f, _bin(GREEN), np.array([0.1, 0.1])), [4 / SIZE, 4 / SIZE])
    np.testing.assert_allclose(colour_centroid(f, _bin(GREEN), np.array([0.95, 0.9])), [26 / SIZE, 26 / SIZE])
    # the stray pixel is nearest (16.5, 12.5) px, yet the nearest block is taken
    np.testing.assert_allclose(colour_centroid(f, _bin(GREEN), np.array([16.5 / SIZE, 12.5 / SIZE])),
                               [4 / SIZE, 4 / SIZE])
    only = _frame({})
    only[5, 5] = GREEN
    np.testing.assert_allclose(colour_centroid(only, _bin(GREEN), np.array([0.9, 0.9])), [5.5 / SIZE] * 2)  # alone


def test_play_goal_takes_the_piece_its_tip_went_to():
    t = 8
    frames = np.stack([_frame({(2, 2): GREEN, (24, 24): GREEN})] * t)
    track = np.zeros((t, 2), np.float32)
    bounds, hist = np.array([[0, 4], [4, 8]]), np.stack([_hist(_bin(GREEN))] * 2)
    contact = np.array([[3, 3], [25, 25]], np.float32)  # the first sub-trajectory went to one block, the second to the other
    g = play_goal(frames, track, bounds, hist, contact, (0, 0), W)
    np.testing.assert_allclose(g[:4], [[4 / SIZE, 4 / SIZE]] * 4)
    np.testing.assert_allclose(g[4:], [[26 / SIZE, 26 / SIZE]] * 4)
    joint = play_goal(frames, track, bounds, hist, contact, (0, 0), W, cue="centroid")  # goal v2: one point for both
    np.testing.assert_allclose(joint[:4], [[15 / SIZE, 15 / SIZE]] * 4)
    np.testing.assert_allclose(joint[4:], joint[:4])


class _Env:
    """A fake env: the green block is at ``xy`` until step() moves it."""

    def __init__(self, xy):
        self.xy, self.cams = xy, ("external", "over_shoulder")

    def obs(self):
        blocks = {} if self.xy is None else {self.xy: GREEN}
        return {"frames": {c: _frame(blocks) for c in self.cams}, "joint_pos_rad": np.zeros(2, np.float32)}

    def reset(self, task, seed):
        return self.obs()

    def step(self, action):
        self.xy = (20, 20) if self.xy is not None else None
        return self.obs()

    def success(self):
        return False


def test_goal_env_locates_the_colour_once_per_episode_and_keeps_it():
    env = GoalEnv(_Env((4, 8)), _bin(GREEN), "external")
    o = env.reset("reach", 0)
    np.testing.assert_allclose(o[GOAL_KEY], [6 / SIZE, 10 / SIZE])
    np.testing.assert_allclose(env.step(np.zeros(3))[GOAL_KEY], o[GOAL_KEY])  # frozen, though the block moved
    assert env.success() is False  # the wrapped env answers the rest
    assert colour_centroid(_frame({}), _bin(GREEN)) is None
    np.testing.assert_allclose(GoalEnv(_Env(None), _bin(GREEN), "external").reset("reach", 0)[GOAL_KEY], [0.5, 0.5])
    with pytest.raises(StageError, match="camera 'wrist'.*Fix"):
        GoalEnv(_Env((4, 8)), _bin(GREEN), "wrist").reset("reach", 0)


def test_goal_env_with_an_anchor_locates_the_piece_nearest_it():
    class Two(_Env):
        def obs(self):
            return {"frames": {c: _frame({(2, 2): GREEN, (24, 24): GREEN}) for c in self.cams}}

    np.testing.assert_allclose(GoalEnv(Two(None), _bin(GREEN), "external", [0.8, 0.7]).reset("t", 0)[GOAL_KEY],
                               [26 / SIZE, 26 / SIZE])
    np.testing.assert_allclose(GoalEnv(Two(None), _bin(GREEN), "external", [0.1, 0.3]).reset("t", 0)[GOAL_KEY],
                               [4 / SIZE, 4 / SIZE])
    np.testing.assert_allclose(GoalEnv(Two(None), _bin(GREEN), "external").reset("t", 0)[GOAL_KEY],
                               [15 / SIZE, 15 / SIZE])  # no anchor: all of the colour


def test_a_colour_not_in_view_points_at_the_anchor_where_asked():
    anchor = [0.8, 0.7]
    absent = GoalEnv(_Env(None), _bin(GREEN), "external", anchor, missing="anchor").reset("t", 0)[GOAL_KEY]
    np.testing.assert_allclose(absent, anchor)  # the retrieved play segments' own cues, not the image centre
    np.testing.assert_allclose(GoalEnv(_Env(None), _bin(GREEN), "external", anchor).reset("t", 0)[GOAL_KEY],
                               [0.5, 0.5])  # control: the default, the image centre
    np.testing.assert_allclose(GoalEnv(_Env((4, 8)), _bin(GREEN), "external", anchor, missing="anchor")
                               .reset("t", 0)[GOAL_KEY], [6 / SIZE, 10 / SIZE])  # in view: located as ever
    np.testing.assert_allclose(GoalEnv(_Env(None), _bin(GREEN), "external", None, missing="anchor")
                               .reset("t", 0)[GOAL_KEY], [0.5, 0.5])  # no anchor to point at
    from pipeline.policy.goal import locate_goal
    with pytest.raises(StageError, match="missing must be one of"):
        locate_goal(_frame({}), _bin(GREEN), anchor, missing="nearest")


def test_cue_from_a_votes_meta_locates_as_goal_env_and_the_runtime_do():
    """Cue.from_meta is the one reader of goal_vote's settings (evaluation and the deployed runtime):
    every setting it reads changes where the cue lands, and a play log's goal is refused."""
    from pipeline.policy.goal import Cue
    anchor = [0.8, 0.7]
    meta = {"colour_bin": _bin(GREEN), "anchor": anchor, "missing": "anchor", "cue_jpeg": 0}
    cue = Cue.from_meta(meta)
    np.testing.assert_allclose(cue.first(_frame({})), anchor)  # not in view: the anchor, as asked
    np.testing.assert_allclose(Cue.from_meta({**meta, "missing": "centre"}).first(_frame({})), [0.5, 0.5])
    env = GoalEnv.from_cue(_Env(None), cue, "external")
    np.testing.assert_allclose(env.reset("t", 0)[GOAL_KEY], anchor)
    assert cue.new_sequencer() is None and env.sequencer is None  # one step: nothing moves the cue on
    with pytest.raises(StageError, match="no colour_bin"):
        Cue.from_meta({"anchor": anchor})


def test_colour_left_makes_the_cue_the_object_that_left_the_tip_point():
    """A push from the side: the tip point lands beside the block (on a red thing), and the block is what left."""
    t = 8
    frames = np.stack([_frame({(2, 2): GREEN, (24, 24): RED})] * t)
    track = np.zeros((t, 2), np.float32)
    bounds, hist = np.array([[0, 4], [4, 8]]), np.stack([_hist(_bin(RED))] * 2)
    contact = np.array([[25, 25], [25, 25]], np.float32)
    tip = play_goal(frames, track, bounds, hist, contact, (0, 0), W)
    np.testing.assert_allclose(tip[:4], [[26 / SIZE, 26 / SIZE]] * 4)  # the default: the tip's colour, red
    left = np.array([_bin(GREEN), -1])  # green left the first one's tip point; nothing left the second's
    got = play_goal(frames, track, bounds, hist, contact, (0, 0), W, left=left)
    np.testing.assert_allclose(got[:4], [[4 / SIZE, 4 / SIZE]] * 4)  # the green block
    np.testing.assert_allclose(got[4:], tip[4:])  # nothing left: the tip's colour
    assert demo_colour(hist, W, left) == (_bin(GREEN), 0)
    assert demo_colour(hist, W, np.array([-1, -1])) == (_bin(RED), 0)
    # the vote reads the same rule; the stage refuses a touch artefact without `left`
    from pipeline.policy.goal import touch_left, vote_colour
    paths = {"a": Artefact("paths", 1, {"bounds": bounds}, {})}
    touch = Artefact("touch", 3, {"hist": hist, "left": left}, {"tip_weight": W})
    ret = _retrieved([[1, 3]], [1.0], ["a"])
    assert vote_colour(ret, {"a": touch}, paths)[0] == _bin(RED)
    assert vote_colour(ret, {"a": touch}, paths, colour="left")[0] == _bin(GREEN)
    with pytest.raises(StageError, match="colour = \"left\" needs"):
        touch_left(Artefact("touch", 2, {"hist": hist}, {"tip_weight": W}), "left")
    with pytest.raises(Exception, match="colour must be one of"):
        from pipeline.stages.goal import GoalParams
        GoalParams(colour="moved")


def _goal_artefact(target):
    return Artefact("goal", 1, {GOAL_KEY: np.asarray(target, np.float32)}, {"goal": "touch_colour", "kind": "play",
                                                                            "camera": "external"})


def test_with_goals_adds_each_logs_cue_and_refuses_a_mismatch():
    ep = synth.episode(0, t=10)
    out = with_goals({"a": ep}, {"a": _goal_artefact(np.zeros((10, 2)))})
    assert out["a"].arrays[GOAL_KEY].shape == (10, 2) and GOAL_KEY not in ep.arrays
    with pytest.raises(StageError, match="goal has 9 rows.*Fix"):
        with_goals({"a": ep}, {"a": _goal_artefact(np.zeros((9, 2)))})
    with pytest.raises(StageError, match="no `goal` input.*Fix"):
        with_goals({"a": ep}, None)


def test_a_base_with_the_goal_cue_acts_on_it():
    """Play where the action's sign is the goal's side (frames and joints say nothing of it): the base
    pretrained with the cue follows it on episodes it never saw. A policy that ignored the cue could not
    pass: each held-out frame is asked both ways and must answer opposite ways."""
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.stages import pretrain

    eps, goals = {}, {}
    for i in range(8):
        ep = synth.episode(100 + i, t=24)
        side = 1.0 if i % 2 else -1.0
        act = ep.arrays["action"].copy()
        act[:, 0] = side
        lid = f"{i:064d}"
        eps[lid] = Artefact("episode", 1, {**ep.arrays, "action": act}, ep.meta)
        goals[lid] = _goal_artefact(np.tile([0.5 + 0.3 * side, 0.5], (24, 1)))
    params = dict(synth.TINY, steps=150, batch=32, lr=3e-3, augment_px=0)
    cued = pretrain.run(pretrain.PretrainParams(**{**params, "goal": "touch_colour"}), {"episodes": eps, "goals": goals})
    assert cued.meta["goal"] == {"kind": "touch_colour", "camera": "external"}
    assert cued.meta["config"]["proprio_keys"][-1] == GOAL_KEY

    def first_action(base, goal_x, ep=None):
        model, norm = load_policy(base)
        ep = eps[next(iter(eps))] if ep is None else ep
        obs = {"frames": {c: ep.arrays[f"frames/{c}"][0] for c in model.cfg.cameras},
               **{k: ep.arrays[k][0] for k in ("joint_pos_rad", "joint_vel_rad_s")}, GOAL_KEY: np.float32([goal_x, 0.5])}
        return ChunkRunner(model, norm).query(obs)[0, 0]  # the first action's first dimension

    # new episodes (frames it never saw), each with the goal on either side: the same frames, opposite actions
    held_out = [synth.episode(300 + i, t=24) for i in range(6)]
    acts = np.array([[first_action(cued, x, ep) for x in (0.2, 0.8)] for ep in held_out])  # (6, 2)
    assert np.all(acts[:, 0] < -0.5) and np.all(acts[:, 1] > 0.5), acts  # it goes where the cue says
    with pytest.raises(StageError, match="no `goal` input"):
        pretrain.run(pretrain.PretrainParams(**{**params, "steps": 1, "goal": "touch_colour"}), {"episodes": eps})


def test_the_goal_stage_on_a_play_log_and_a_hand_demo(tmp_path):
    from pipeline.runner import failed, run, status
    from stores.local import LocalStore
    from tests.schemas.world import make_world

    cfg, _, _ = make_world(tmp_path, n_play=2, n_hand=1)
    store = LocalStore(tmp_path / "store")
    plan = run(store, cfg, ["goal", "ingest"], echo=lambda m: None)
    assert failed(plan) == []
    out = status(store, cfg, ["goal", "ingest"]).out
    for lg in plan.logs["play"]:
        g = Artefact.from_bytes(store.get(out["goal"][lg.log_id].output))
        n = len(Artefact.from_bytes(store.get(out["ingest"][lg.log_id].output)).arrays["action"])
        assert g.arrays[GOAL_KEY].shape == (n, 2) and g.meta["kind"] == "play"
        assert np.all((g.arrays[GOAL_KEY] >= 0) & (g.arrays[GOAL_KEY] <= 1.5))
    (demo,) = plan.logs["demo"]
    g = Artefact.from_bytes(store.get(out["goal"][demo.log_id].output))
    assert g.meta["kind"] == "hand" and isinstance(g.meta["colour_bin"], int) and not g.arrays
    assert g.meta["cue"] == "piece" and len(g.meta["anchor"]) == 2  # the demo's tip point picks the piece


def test_the_goal_stages_place_rule_reads_the_logged_gripper_channel(tmp_path):
    from pipeline.runner import failed, run, status
    from stores.local import LocalStore
    from tests.schemas.world import make_world

    cfg, _, _ = make_world(tmp_path, n_play=1, n_hand=0, extra=["stages.goal.place='release'"])
    store = LocalStore(tmp_path / "store")
    assert failed(run(store, cfg, ["goal"], echo=lambda m: None)) == []
    (g,) = [Artefact.from_bytes(store.get(o.output)) for o in status(store, cfg, ["goal"]).out["goal"].values()]
    assert g.meta["place"] == "release" and g.meta["gripper_dim"] == -1
    bad, _, _ = make_world(tmp_path / "bad", n_play=1, n_hand=0,
                           extra=["stages.goal.place='release'", "stages.goal.gripper_dim=9"])
    errors = [o.error for o in failed(run(store, bad, ["goal"], echo=lambda m: None))]
    assert errors and all("action channel 9" in e and "gripper_dim" in e for e in errors)


def test_goal_recording_shows_the_cue_on_the_frames(tmp_path):
    from rerun.chunk import RrdReader

    from pipeline.stages import goal
    from viz import record

    ep = synth.episode(0, t=6)
    track = Artefact("track", 1, {"xy_px": np.zeros((6, 2), np.float32)}, {})
    out = _goal_artefact(np.full((6, 2), 0.25))
    rrd = record("goal", goal.GoalParams(), {"episode": ep, "track": track}, out, title="t", node="goal", log_id="e" * 64)
    (tmp_path / "g.rrd").write_bytes(rrd)
    paths = set(RrdReader(str(tmp_path / "g.rrd")).store().schema().entity_paths())
    assert {"/goal/frame", "/goal/frame/goal", "/goal/summary"} <= paths


def _retrieved(windows, weights, log_ids, query=None):
    n = len(windows)
    return Artefact("retrieved", 1, {"log_index": np.arange(n, dtype=np.int32) % len(log_ids),
                                     "window": np.asarray(windows, np.int64), "weight": np.asarray(weights, float),
                                     "query": np.zeros(n, np.int32) if query is None else np.asarray(query, np.int32)},
                    {"log_ids": list(log_ids)})


def test_the_vote_takes_the_colour_the_robot_touched_in_the_retrieved_segments():
    from pipeline.policy.goal import vote_colour

    paths = {lid: Artefact("paths", 1, {"bounds": np.array([[0, 10], [10, 20]])}, {}) for lid in ("a", "b")}
    touch = Artefact("touch", 2, {"hist": np.stack([_hist(_bin(GREEN)), _hist(None, wide_bin=_bin(RED))])},
                     {"tip_weight": W})
    touches = {"a": touch, "b": touch}
    # two windows in green-tipped segments outweigh one in a segment whose tip held no colour (its wide: red)
    colour, votes, anchor = vote_colour(_retrieved([[2, 6], [3, 8], [12, 15]], [1.0, 1.0, 1.5], ["a", "b", "a"]),
                                        touches, paths)
    assert colour == _bin(GREEN) and votes == {_bin(GREEN): 2.0, _bin(RED): 1.5} and anchor is None
    colour, _, _ = vote_colour(_retrieved([[2, 6], [12, 15]], [1.0, 1.5], ["a", "b"]), touches, paths)
    assert colour == _bin(RED)  # control: the weights decide
    # with the play logs' goal cues: the anchor is the winners' cues, weighted (a's at 0.2, b's at 0.6)
    goals = {lid: Artefact("goal", 2, {GOAL_KEY: np.full((20, 2), v, np.float32)}, {}) for lid, v in (("a", 0.2), ("b", 0.6))}
    _, _, anchor = vote_colour(_retrieved([[2, 6], [3, 8], [12, 15]], [1.0, 3.0, 1.5], ["a", "b", "a"]),
                               touches, paths, goals)
    np.testing.assert_allclose(anchor, [0.5, 0.5], rtol=1e-6)  # (1 x 0.2 + 3 x 0.6) / 4; the red window is out
    # windows of later sub-trajectories do not vote (evaluation locates the first one's colour)
    assert vote_colour(_retrieved([[2, 6]], [1.0], ["a"], query=[1]), touches, paths) == (None, {}, None)
    with pytest.raises(StageError, match="no touch or paths.*Fix"):
        vote_colour(_retrieved([[2, 6]], [1.0], ["zz"]), touches, paths)


def test_goal_vote_falls_back_to_the_demos_own_colour():
    from pipeline.stages import goal_vote

    own = Artefact("goal", 2, {}, {"goal": "touch_colour", "kind": "hand", "camera": "external", "colour_bin": 7,
                                   "cue": "piece", "anchor": [0.25, 0.75]})
    empty = _retrieved(np.zeros((0, 2)), [], ["a"])
    out = goal_vote.run(goal_vote.GoalVoteParams(), {"own": own, "retrieved": empty, "touches": {}, "paths": {},
                                                      "goals": {}})
    assert out.meta["colour_bin"] == 7 and out.meta["source"] == "own" and out.meta["anchor"] == [0.25, 0.75]
    assert "missing" not in out.meta  # the default (the image centre) leaves the artefact as it was
    args = {"own": own, "retrieved": empty, "touches": {}, "paths": {}, "goals": {}}
    assert goal_vote.run(goal_vote.GoalVoteParams(missing="anchor"), args).meta["missing"] == "anchor"
    with pytest.raises(Exception, match="missing must be one of"):
        goal_vote.GoalVoteParams(missing="nowhere")
    play = Artefact("goal", 1, {}, {"goal": "touch_colour", "kind": "play", "camera": "external"})
    with pytest.raises(StageError, match="not a hand demo"):
        goal_vote.run(goal_vote.GoalVoteParams(), {"own": play, "retrieved": empty, "touches": {}, "paths": {}})


def test_the_goal_stage_refuses_mismatched_touch_paths_and_track():
    from pipeline.stages import goal

    ep = synth.episode(0, t=12)
    paths = Artefact("paths", 1, {"rel_xy": np.zeros((10, 2), np.float32), "offsets": np.array([0, 10]),
                                  "bounds": np.array([[0, 11]])}, {})
    touch = Artefact("touch", 2, {"hist": np.stack([_hist(None)] * 2), "xy_px": np.zeros((2, 2), np.float32)},
                     {"tip_weight": W, "kind": "play", "camera": "external", "tip_offset_px": [0.0, 0.0]})
    track = Artefact("track", 1, {"xy_px": np.zeros((12, 2), np.float32)}, {})
    with pytest.raises(StageError, match="2 sub-trajectories, the paths 1.*Fix: re-run touch"):
        goal.run(goal.GoalParams(), {"episode": ep, "touch": touch, "paths": paths, "track": track})
    one = Artefact("touch", 2, {"hist": _hist(None)[None], "xy_px": np.zeros((1, 2), np.float32)}, touch.meta)
    short = Artefact("track", 1, {"xy_px": np.zeros((5, 2), np.float32)}, {})
    with pytest.raises(StageError, match="track has 5 points, the episode 12 frames.*Fix"):
        goal.run(goal.GoalParams(), {"episode": ep, "touch": one, "paths": paths, "track": short})


def test_goal_vote_with_a_sequence_votes_every_sub_trajectory_its_own_colour():
    """Issue 27: each hand sub-trajectory's cue comes from its own retrieved windows; without a
    sequence the artefact is what it was (no subgoals, no sequencer)."""
    from pipeline.stages import goal_vote

    paths = {lid: Artefact("paths", 1, {"bounds": np.array([[0, 10], [10, 20]])}, {}) for lid in ("a", "b")}
    touch = Artefact("touch", 2, {"hist": np.stack([_hist(_bin(GREEN)), _hist(_bin(RED))])}, {"tip_weight": W})
    own = Artefact("goal", 2, {}, {"goal": "touch_colour", "kind": "hand", "camera": "external", "colour_bin": 7,
                                   "cue": "centroid"})
    # query 0's windows sit in green-tipped sub-trajectories, query 1's in red ones; query 2 retrieved nothing
    ret = _retrieved([[2, 6], [3, 8], [12, 15]], [1.0, 1.0, 1.5], ["a", "b", "a"], query=[0, 0, 1])
    ret.arrays["query_window"] = np.array([[0, 5], [5, 9], [9, 12]], np.int64)
    args = {"own": own, "retrieved": ret, "touches": {"a": touch, "b": touch}, "paths": paths, "goals": {}}
    plain = goal_vote.run(goal_vote.GoalVoteParams(), args)
    assert plain.meta["colour_bin"] == _bin(GREEN) and "subgoals" not in plain.meta and "sequencer" not in plain.meta
    seq = goal_vote.run(goal_vote.GoalVoteParams(sequence="pause", still_steps=3), args)
    assert [g["colour_bin"] for g in seq.meta["subgoals"]] == [_bin(GREEN), _bin(RED), 7]
    assert [g["source"] for g in seq.meta["subgoals"]] == ["retrieved", "retrieved", "own"]
    assert seq.meta["colour_bin"] == plain.meta["colour_bin"]  # the first cue is the plain one
    assert seq.meta["sequencer"]["kind"] == "pause" and seq.meta["sequencer"]["still_steps"] == 3
    with pytest.raises(Exception, match="sequence must be one of"):
        goal_vote.GoalVoteParams(sequence="clock")
    with pytest.raises(Exception, match="still_steps must be >= 1"):
        goal_vote.GoalVoteParams(sequence="pause", still_steps=0)


def test_a_one_step_demo_gets_no_sequence():
    from pipeline.stages import goal_vote

    paths = {"a": Artefact("paths", 1, {"bounds": np.array([[0, 10], [10, 20]])}, {})}
    touch = Artefact("touch", 2, {"hist": np.stack([_hist(_bin(GREEN)), _hist(_bin(RED))])}, {"tip_weight": W})
    own = Artefact("goal", 2, {}, {"goal": "touch_colour", "kind": "hand", "camera": "external", "colour_bin": 7,
                                   "cue": "centroid"})
    ret = _retrieved([[2, 6]], [1.0], ["a"])
    ret.arrays["query_window"] = np.array([[0, 9]], np.int64)
    args = {"own": own, "retrieved": ret, "touches": {"a": touch}, "paths": paths, "goals": {}}
    assert goal_vote.run(goal_vote.GoalVoteParams(sequence="pause"), args).meta == \
        goal_vote.run(goal_vote.GoalVoteParams(), args).meta


def test_missing_next_tries_the_votes_runners_up_in_order_then_the_anchor():
    from pipeline.policy.goal import locate_goal

    anchor = [0.8, 0.7]
    only_red = _frame({(4, 8): RED})
    blue = (0, 0, 220)
    # the winner (green) is not in view: the first runner-up in view (red, past blue) is located
    np.testing.assert_allclose(locate_goal(only_red, _bin(GREEN), None, "next", [_bin(blue), _bin(RED)]),
                               [6 / SIZE, 10 / SIZE])
    # control: "anchor" ignores the runners-up, and the winner in view wins whatever they are
    np.testing.assert_allclose(locate_goal(only_red, _bin(GREEN), anchor, "anchor", [_bin(RED)]), anchor)
    np.testing.assert_allclose(locate_goal(_frame({(20, 20): GREEN, (4, 8): RED}), _bin(GREEN), None, "next",
                                           [_bin(RED)]), [22 / SIZE, 22 / SIZE])
    # none in view: the anchor, or without one the image centre
    np.testing.assert_allclose(locate_goal(_frame({}), _bin(GREEN), anchor, "next", [_bin(RED)]), anchor)
    np.testing.assert_allclose(locate_goal(_frame({}), _bin(GREEN), None, "next", [_bin(RED)]), [0.5, 0.5])
    # GoalEnv reads them as evaluation does
    env = GoalEnv(_Env((4, 8)), _bin(RED), "external", None, missing="next", runners_up=[_bin(GREEN)])
    np.testing.assert_allclose(env.reset("t", 0)[GOAL_KEY], [6 / SIZE, 10 / SIZE])  # red is absent: the green block
    np.testing.assert_allclose(GoalEnv(_Env((4, 8)), _bin(RED), "external", None, missing="next")
                               .reset("t", 0)[GOAL_KEY], [0.5, 0.5])  # no runners-up: as "anchor" without one


def _green_red_vote_inputs(windows, weights, log_ids) -> dict:
    """goal_vote's inputs: two play logs "a" and "b" whose first sub-trajectory is green-tipped and second
    red (wide window only), and a hand demo whose own colour is bin 7."""
    paths = {lid: Artefact("paths", 1, {"bounds": np.array([[0, 10], [10, 20]])}, {}) for lid in ("a", "b")}
    touch = Artefact("touch", 2, {"hist": np.stack([_hist(_bin(GREEN)), _hist(None, wide_bin=_bin(RED))])},
                     {"tip_weight": W})
    own = Artefact("goal", 2, {}, {"goal": "touch_colour", "kind": "hand", "camera": "external", "colour_bin": 7,
                                   "cue": "centroid"})
    return {"own": own, "retrieved": _retrieved(windows, weights, log_ids), "touches": {"a": touch, "b": touch},
            "paths": paths}


def test_goal_vote_with_missing_next_records_the_runners_up_best_first():
    from pipeline.stages import goal_vote

    args = _green_red_vote_inputs([[2, 6], [3, 8], [12, 15]], [1.0, 1.0, 1.5], ["a", "b", "a"])
    out = goal_vote.run(goal_vote.GoalVoteParams(missing="next"), args)
    assert out.meta["colour_bin"] == _bin(GREEN) and out.meta["runners_up"] == [_bin(RED)]
    assert "runners_up" not in goal_vote.run(goal_vote.GoalVoteParams(missing="anchor"), args).meta


def test_cue_jpeg_locates_a_shade_only_compression_makes_beside_the_object():
    """Play's frames are JPEG; a vote can be for a shade the codec gives an object's edge, which a clean
    render lacks. With ``cue_jpeg`` the first frame goes through JPEG first, and the shade is found on the
    object; without it the cue falls back (issue 26, docs/findings/affordances.md)."""
    from pipeline.policy.goal import jpeg_round_trip, locate_goal
    from pipeline.stages import goal_vote

    clean = _frame({(4, 4): GREEN, (20, 14): RED})
    raw_bins = set(np.unique(colour_bins(clean)).tolist())
    jpeg = colour_bins(jpeg_round_trip(clean, 90))
    shades = [b for b in np.unique(jpeg).tolist() if b >= 0 and b not in raw_bins]
    assert shades, "JPEG at quality 90 added no colour bin to the frame"
    shade = max(shades, key=lambda b: int((jpeg == b).sum()))
    np.testing.assert_allclose(locate_goal(clean, shade), [0.5, 0.5])  # not in the clean frame: the centre
    found = locate_goal(clean, shade, jpeg_quality=90) * SIZE  # px
    assert min(np.hypot(*(found - [6, 6])), np.hypot(*(found - [22, 16]))) < 4, found  # on one of the blocks
    assert np.array_equal(jpeg_round_trip(clean, 0), clean)
    env = GoalEnv(_Env((4, 8)), shade, "external", jpeg_quality=90)  # evaluation reads it the same way
    np.testing.assert_allclose(env.reset("t", 0)[GOAL_KEY], locate_goal(_Env((4, 8)).obs()["frames"]["external"],
                                                                        shade, jpeg_quality=90))
    with pytest.raises(Exception, match="cue_jpeg must be a JPEG quality"):
        goal_vote.GoalVoteParams(cue_jpeg=101)


def test_goal_vote_records_cue_jpeg_only_when_set():
    from pipeline.stages import goal_vote

    args = _green_red_vote_inputs([[2, 6], [3, 8]], [1.0, 1.0], ["a", "b"])
    assert goal_vote.run(goal_vote.GoalVoteParams(cue_jpeg=90), args).meta["cue_jpeg"] == 90
    assert "cue_jpeg" not in goal_vote.run(goal_vote.GoalVoteParams(), args).meta
