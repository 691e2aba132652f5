"""The deployable policy: base + LoRA merged, normalisation folded in, written as ONNX.

Inputs and outputs of the exported graph (B = batch, dynamic; the rest fixed by the policy config):

    frames  (B, V, S, S, 3) uint8   RGB views in ``cameras`` order, each area-resized (cv2.INTER_AREA)
                                    to S x S px; the policy scales pixels itself (/255 - 0.5)
    proprio (B, J) float32          raw ``proprio_keys`` arrays concatenated, in their units
                                    (joint_pos_rad: rad; joint_vel_rad_s: rad/s); normalised inside
    action  (B, K, A) float32       the next K actions (one per camera frame), raw units like the
                                    play logs' /action topic; de-normalised inside

The same facts travel in the model's ``metadata_props``, each value JSON, so a robot computer needs
only the .onnx file and the torch-free runtime (pipeline/deploy/, docs/deploy.md):

    hand.format          pipeline/deploy/metadata.py FORMAT_VERSION (2 adds hand.execution, hand.camera_px and
                         the proprio dims; format 1 had no hand.format)
    hand.io              ``io_doc``: inputs and outputs, cameras, proprio keys and their widths
    hand.policy_config   the PolicyConfig (image_size, chunk, cameras, proprio_keys ...)
    hand.execution       how chunks become actions: {execution, m, newest_first, average_gripper, gripper_dim}
                         (the evaluate stage's execution / ensemble_* params, ``runtime_meta``)
    hand.camera_px       the square size the evaluation rendered (and ingest resized) camera frames to;
                         the runtime area-resizes frames to it first, then to image_size
    hand.goal            where the runtime locates target_px: {kind, camera, colour_bin, anchor?, missing?, cue_jpeg?,
                         subgoals?, sequencer?} (only for a policy that reads the goal cue; a long-horizon
                         demo's cue per sub-trajectory and when to move on, pipeline/policy/sequencer.py)
    hand.task, hand.method, hand.kind, hand.adapter, hand.demo_log_id   what it was trained for, from what

The colour-keypoint features (``model.colour_keypoints``) use ``bincount`` and bit operations,
which ONNX lacks; ``colour_keypoints_onehot`` computes the same sums with a one-hot product and
stands in for it while the graph is traced.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from pipeline.deploy.metadata import FORMAT_VERSION
from pipeline.errors import MissingExtraError
from pipeline.policy import model as M
from pipeline.policy.control import EXECUTION_DEFAULTS, proprio_dims
from pipeline.policy.data import Normaliser

OPSET = 17


def io_doc(cfg) -> dict:
    """Names, shapes, dtypes and units of the exported graph's inputs and outputs."""
    s, v = cfg.image_size, len(cfg.cameras)
    return {
        "inputs": {
            "frames": {"shape": ["B", v, s, s, 3], "dtype": "uint8", "cameras": list(cfg.cameras),
                       "units": "RGB 0-255, each view area-resized to image_size x image_size px"},
            "proprio": {"shape": ["B", cfg.proprio_dim], "dtype": "float32", "keys": list(cfg.proprio_keys),
                        "dims": proprio_dims(tuple(cfg.proprio_keys), cfg.proprio_dim),
                        "units": "raw: rad for joint_pos_rad, rad/s for joint_vel_rad_s, (x, y) / image size for "
                                 "target_px (the goal cue: where metadata goal.colour_bin lies in the first frame of "
                                 "goal.camera -- its connected piece nearest goal.anchor where given -- "
                                 "pipeline/policy/goal.py colour_centroid); normalised inside"},
        },
        "outputs": {
            "action": {"shape": ["B", cfg.chunk, cfg.action_dim], "dtype": "float32",
                       "units": "raw action units (the play logs' /action), one per frame; de-normalised inside"},
        },
    }


def runtime_meta(base_meta: dict, goal_meta: dict | None, ev) -> dict:
    """What the runtime needs beyond the graph: ``hand.execution`` from the evaluate params ``ev``
    (execution, ensemble_*, image_size), and for a base that reads the goal cue ``hand.goal``: the
    demo's colour (``goal_meta``: a goal or goal_vote artefact's meta) located as ``GoalEnv`` does,
    in the first frame of the base's goal camera; ``hand.camera_px``, the evaluation's render size."""
    out: dict = {"execution": {**EXECUTION_DEFAULTS, "execution": ev.execution, "m": float(ev.ensemble_m),
                               "newest_first": bool(ev.ensemble_newest_first),
                               "average_gripper": bool(ev.ensemble_gripper)},
                 "camera_px": int(ev.image_size)}
    if base_meta.get("goal") and goal_meta is not None:
        anchor = goal_meta.get("anchor")
        out["goal"] = {**base_meta["goal"], "camera": str(base_meta["goal"].get("camera") or "external"),
                       "colour_bin": None if goal_meta.get("colour_bin") is None else int(goal_meta["colour_bin"]),
                       **({"anchor": [float(x) for x in anchor]} if anchor is not None else {}),
                       **({"missing": str(goal_meta["missing"])} if goal_meta.get("missing") else {}),
                       **({"runners_up": [int(b) for b in goal_meta["runners_up"]]} if goal_meta.get("runners_up") else {}),
                       **({"cue_jpeg": int(goal_meta["cue_jpeg"])} if goal_meta.get("cue_jpeg") else {}),
                       **({"subgoals": list(goal_meta["subgoals"]), "sequencer": dict(goal_meta["sequencer"])}
                          if goal_meta.get("subgoals") and goal_meta.get("sequencer") else {})}
    return out


def colour_keypoints_onehot(img_u8: torch.Tensor) -> torch.Tensor:
    """Same as ``model.colour_keypoints`` with ONNX-exportable ops. (B, S, S, 3) uint8 -> (B, NB * 4)."""
    b, s = img_u8.shape[0], img_u8.shape[1]
    c = torch.div(img_u8.flatten(1, 2).long(), 8, rounding_mode="floor")  # (B, S*S, 3) 5-bit channels
    idx = M._colour_lut(img_u8.device)[c[..., 0] * 1024 + c[..., 1] * 32 + c[..., 2]]  # (B, S*S), -1 = none
    onehot = (idx[..., None] == torch.arange(M.CK_BINS, device=img_u8.device)).float()  # (B, S*S, NB)
    grid = (torch.arange(s, dtype=torch.float32, device=img_u8.device) + 0.5) / s * 2 - 1
    basis = torch.stack([grid.repeat(s), grid.repeat_interleave(s), torch.ones(s * s, device=img_u8.device)], -1)
    sums = onehot.transpose(1, 2) @ basis  # (B, NB, 3): per bin the sums of x, of y (pixel centres), the count
    mass = sums[..., 2]  # (B, NB) pixels per bin
    cx = sums[..., 0] / mass.clamp(min=1)
    cy = sums[..., 1] / mass.clamp(min=1)
    feats = torch.stack([cx, cy, (mass > 0).float(), torch.log1p(mass) / math.log(s * s)], -1)  # (B, NB, 4)
    return feats.reshape(b, -1)


@contextlib.contextmanager
def exportable_ops():
    """While tracing: the one-hot colour keypoints in place of the bincount ones."""
    saved = M.colour_keypoints
    M.colour_keypoints = colour_keypoints_onehot
    try:
        yield
    finally:
        M.colour_keypoints = saved


class DeployPolicy(nn.Module):
    """raw observation -> raw action chunk: normalise proprio, run the (merged) policy, de-normalise."""

    def __init__(self, policy: nn.Module, norm: Normaliser):
        super().__init__()
        self.policy = policy.eval()
        for name, a in (("pm", norm.pm), ("ps", norm.ps), ("am", norm.am), ("as_", norm.as_)):
            self.register_buffer(name, torch.as_tensor(np.asarray(a, np.float32)))

    def forward(self, frames: torch.Tensor, proprio: torch.Tensor) -> torch.Tensor:
        a_n = self.policy(frames, (proprio - self.pm) / self.ps)  # (B, K, A) normalised
        return a_n * self.as_ + self.am  # (B, K, A) raw units


def export_onnx(policy: nn.Module, norm: Normaliser, path: str | os.PathLike, meta: dict | None = None) -> Path:
    """Write ``DeployPolicy(policy, norm)`` to ``path`` (a merged policy: see ``policy.merge``)."""
    try:
        import onnx
    except ImportError:
        raise MissingExtraError("onnx", "deploy", "exporting an ONNX policy") from None
    cfg = policy.cfg
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    dep = DeployPolicy(policy, norm).eval()
    s = cfg.image_size
    frames = torch.zeros((1, len(cfg.cameras), s, s, 3), dtype=torch.uint8)
    proprio = torch.as_tensor(norm.pm, dtype=torch.float32)[None]  # (1, J)
    tmp = path.with_name(f".{path.name}.tmp")
    with exportable_ops(), warnings.catch_warnings(), torch.no_grad():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation and tracer notes
        torch.onnx.export(dep, (frames, proprio), str(tmp), input_names=["frames", "proprio"],
                          output_names=["action"], opset_version=OPSET, dynamo=False,
                          dynamic_axes={"frames": {0: "B"}, "proprio": {0: "B"}, "action": {0: "B"}})
    m = onnx.load(str(tmp))
    from pipeline.config import to_dict

    meta = {"execution": dict(EXECUTION_DEFAULTS), **(meta or {})}
    props = {"hand.format": json.dumps(FORMAT_VERSION), "hand.io": json.dumps(io_doc(cfg)),
             "hand.policy_config": json.dumps(to_dict(cfg)), **{f"hand.{k}": json.dumps(v) for k, v in meta.items()}}
    for k, v in props.items():
        e = m.metadata_props.add()
        e.key, e.value = k, v
    m.doc_string = "HAND policy (LoRA merged). Inputs/outputs: see metadata hand.io"
    onnx.checker.check_model(m)
    onnx.save(m, str(tmp))
    os.replace(tmp, path)
    return path
