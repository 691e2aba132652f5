"""``Policy``: an exported HAND policy (.onnx) run on a robot, with onnxruntime, numpy and opencv only.

    policy = Policy.load("policy.onnx")
    policy.reset(first_frames)                          # each episode: locates the goal cue
    action = policy.act(frames, joint_pos, joint_vel)   # each control step (5 Hz): (A,) float64

``frames`` is ``{camera: (H, W, 3) uint8 RGB}`` (or a (V, H, W, 3) array in ``policy.cameras``
order); each view is area-resized to the metadata's ``camera_px`` (the size the play logs were
ingested and the evaluation rendered at), then to the policy's ``image_size``. The preprocessing,
the goal cue and the temporal ensembling are evaluation's own code (pipeline/policy/control.py,
goal.locate_goal), so the file runs here as it ran when it was scored.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from pipeline.deploy.metadata import Metadata, read_metadata
from pipeline.errors import DeployError, MissingExtraError
from pipeline.policy.control import Ensembler, proprio_vector, resize_frames, view_stack
from pipeline.policy.goal import GOAL_KEY, Cue

JOINT_KEYS = {"joint_pos_rad": "joint_pos", "joint_vel_rad_s": "joint_vel"}  # proprio key -> act() argument


class Policy:
    def __init__(self, session, meta: Metadata, path: str | os.PathLike):
        self.session, self.meta, self.path = session, meta, str(path)
        ex = dict(meta.execution)
        self.ens = Ensembler(meta.chunk, ex.pop("execution"), **ex)
        self.cue: Cue | None = None  # how the goal cue is located: read from meta.goal by reset()
        self.target: np.ndarray | None = None  # (2,) float32 the goal cue, set by reset()
        self.sequencer = None  # a long-horizon demo's: moves the cue to the next subgoal (set by reset())
        self.fresh = True  # no act() since the last reset(): the sequencer starts on the next

    @classmethod
    def load(cls, path: str | os.PathLike, threads: int = 1) -> "Policy":
        """Open ``path`` on the CPU with ``threads`` intra-op threads (1: one core, batch-1 control)."""
        try:
            import onnxruntime as ort
        except ImportError:
            raise MissingExtraError("onnxruntime", "deploy", "running an exported policy") from None
        if not Path(path).is_file():
            raise DeployError(path, "the policy file", "an .onnx file written by `hand export onnx`", "no such file")
        opts = ort.SessionOptions()
        opts.intra_op_num_threads, opts.inter_op_num_threads = int(threads), 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        try:
            sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
        except Exception as e:  # noqa: BLE001 - onnxruntime's own error types
            raise DeployError(path, "the policy file", "an ONNX model", f"a file onnxruntime cannot load ({e})") from None
        return cls(sess, read_metadata(sess.get_modelmeta().custom_metadata_map, path), path)

    # -- what the file expects ---------------------------------------------------------------
    @property
    def cameras(self) -> tuple[str, ...]:
        return self.meta.cameras

    @property
    def n_joints(self) -> int | None:
        k = next((k for k in JOINT_KEYS if k in self.meta.proprio_keys), None)
        return None if k is None else self.meta.width(k)

    def __repr__(self) -> str:
        m = self.meta
        return (f"Policy({self.path!r}: task {m.task!r}, cameras {list(m.cameras)}, {m.image_size} px, proprio "
                f"{dict(zip(m.proprio_keys, m.proprio_dims))}, chunk {m.chunk} x {m.action_dim}, {m.execution})")

    # -- the control loop --------------------------------------------------------------------
    def reset(self, first_frames: Mapping[str, np.ndarray] | np.ndarray) -> None:
        """Start an episode: forget earlier chunks and locate the goal cue in ``first_frames`` (its goal camera)."""
        self.ens.reset()
        views = self._views(first_frames, self._goal_cameras())
        if self.meta.reads_goal:
            self.cue = Cue.from_meta(self.meta.goal)
            self.target = self.cue.first(views[self.meta.goal["camera"]])
            self.sequencer = self.cue.new_sequencer(self.meta.goal["camera"])
        self.fresh = True

    def _advance(self, views: Mapping[str, np.ndarray], joint_vel) -> None:
        """A long-horizon demo: after the episode's first step, the sequencer reads the joint velocities
        (and, for "moved", the views) and, when it moves on, the next subgoal is located in these views
        (as ``goal.GoalEnv.step``)."""
        if self.fresh or self.sequencer is None:
            self.fresh = False
            return
        if joint_vel is None:
            raise DeployError(self.path, "joint_vel", "the arm's joint velocities (rad/s)", "None",
                              fix="pass joint_vel: this policy's goal cue moves on when the arm pauses")
        before = self.sequencer.k
        if self.sequencer.step({"joint_vel_rad_s": np.asarray(joint_vel, np.float64), "frames": views}) != before:
            self.target = self.cue.subgoal(views[self.meta.goal["camera"]], self.sequencer.k)

    def act(self, frames: Mapping[str, np.ndarray] | np.ndarray, joint_pos: np.ndarray | None,
            joint_vel: np.ndarray | None = None, **proprio: np.ndarray) -> np.ndarray:
        """One control step -> the (A,) float64 action to send now, in the play logs' /action units.
        ``joint_pos`` rad, ``joint_vel`` rad/s; ``proprio``: any other array the file's proprio keys name."""
        if self.meta.reads_goal and self.target is None:
            raise DeployError(self.path, "act()", "reset(first_frames) at the start of each episode",
                              "act() before any reset()", fix="call policy.reset(frames) with the episode's first frames")
        obs = {**proprio, **self._joints(joint_pos=joint_pos, joint_vel=joint_vel)}
        views = self._views(frames, tuple(dict.fromkeys(self.cameras + self._goal_cameras())))  # each resized once
        if self.meta.reads_goal:
            self._advance(views, joint_vel)
            obs[GOAL_KEY] = self.target
        return self.ens.step(lambda: self.chunk(views, obs))

    def chunk(self, views: Mapping[str, np.ndarray], obs: Mapping[str, Any]) -> np.ndarray:
        """One query: views {camera: (H, W, 3) uint8}, proprio arrays by key -> the raw (K, A) chunk."""
        m = self.meta
        frames = view_stack(views, m.cameras, m.image_size)[None]  # (1, V, S, S, 3)
        try:
            q = proprio_vector(obs, m.proprio_keys)[None].astype(np.float32)  # (1, J) raw units
        except Exception as e:  # noqa: BLE001 - a missing key, as the shared helper words it
            raise DeployError(self.path, "proprio", f"arrays {list(m.proprio_keys)}", f"{sorted(obs)} ({e})") from None
        return self.session.run(["action"], {"frames": frames, "proprio": q})[0][0]  # (K, A)

    # -- input checks ------------------------------------------------------------------------
    def _goal_cameras(self) -> tuple[str, ...]:
        return (self.meta.goal["camera"],) if self.meta.reads_goal else ()

    def _views(self, frames, cameras: tuple[str, ...]) -> dict[str, np.ndarray]:
        """The named views, checked, each area-resized to ``camera_px``."""
        if not isinstance(frames, Mapping):
            arr = np.asarray(frames)
            if arr.ndim != 4 or len(arr) != len(self.cameras):
                raise DeployError(self.path, "frames", f"{{camera: (H, W, 3) uint8}} or a ({len(self.cameras)}, H, W, 3) "
                                  f"array in camera order {list(self.cameras)}", f"an array of shape {arr.shape}")
            frames = dict(zip(self.cameras, arr))
        missing = [c for c in cameras if c not in frames]
        if missing:
            raise DeployError(self.path, "frames", f"cameras {list(cameras)}", f"{sorted(frames)} (missing {missing})",
                              fix="pass one frame per camera the policy was trained on, by name")
        out = {}
        for c in cameras:
            f = np.asarray(frames[c])
            if f.ndim != 3 or f.shape[2] != 3 or f.dtype != np.uint8 or min(f.shape[:2]) < 8:
                raise DeployError(self.path, f"frames[{c!r}]", "an (H, W, 3) uint8 RGB image, H and W >= 8",
                                  f"{f.dtype} {f.shape}")
            px = self.meta.camera_px
            out[c] = f if px is None else resize_frames(f, int(px))
        return out

    def _joints(self, **given: np.ndarray | None) -> dict[str, np.ndarray]:
        out = {}
        for key, arg in JOINT_KEYS.items():
            v = given[arg]
            if key not in self.meta.proprio_keys:
                continue
            want = self.meta.width(key)
            if v is None:
                raise DeployError(self.path, arg, f"{want} values ({key})", "None")
            v = np.asarray(v, np.float32).reshape(-1)
            if len(v) != want:
                raise DeployError(self.path, arg, f"{want} values ({key}, one per joint)", f"{len(v)} values",
                                  fix="pass the arm's joints in the order of the play logs' /joint_states")
            if not np.all(np.isfinite(v)):
                raise DeployError(self.path, arg, "finite values", f"{v.tolist()}")
            out[key] = v
        return out


class ObsActor:
    """The runtime as ``rollout`` drives a policy: called with the env's observation dicts; the first call
    after ``reset()`` locates the goal cue in that observation's frames, like ``GoalEnv.reset``."""

    def __init__(self, policy: Policy):
        self.policy, self.fresh = policy, True

    def reset(self) -> None:
        self.fresh = True

    def switched_at(self) -> list[int]:
        """The steps the runtime's sequencer moved the cue on at this episode (empty without one)."""
        seq = self.policy.sequencer
        return list(seq.switched_at) if seq is not None else []

    def __call__(self, obs: Mapping[str, Any]) -> np.ndarray:
        if self.fresh:
            self.policy.reset(obs["frames"])
            self.fresh = False
        extra = {k: obs[k] for k in self.policy.meta.proprio_keys if k not in JOINT_KEYS and k != GOAL_KEY and k in obs}
        return self.policy.act(obs["frames"], obs.get("joint_pos_rad"), obs.get("joint_vel_rad_s"), **extra)
