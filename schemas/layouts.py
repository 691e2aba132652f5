"""Every artefact's layout, with its version. Stages write these; readers check them.

Conventions (schemas/artefact.py): windows are [start, end) -- END INDICES ARE EXCLUSIVE;
units live in names; images are RGB uint8 (T, H, W, 3); log ids are content hashes.

Bump a schema's version when its layout changes, and bump the producing stage's version too.
Binding: the runner checks every artefact against its stage's layout before storing it
(``schemas/validate.py``); an undeclared or missing field fails the task.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from schemas.artefact import Artefact


@dataclass(frozen=True)
class Schema:
    """One layout. ``schemas/validate.py`` reads these strings: write arrays as "dtype (shape) meaning"
    ("e.g. ..." = advisory), mark a field that may be absent with "(optional)"."""

    name: str
    version: int
    arrays: dict[str, str]  # array name -> "dtype (shape) meaning"
    meta: dict[str, str]  # meta key -> meaning

    def artefact(self, arrays: dict[str, Any], meta: dict[str, Any]) -> Artefact:
        """An artefact of this layout and version (the runner validates it before storing)."""
        return Artefact(self.name, self.version, arrays, meta)


SCHEMAS: dict[str, Schema] = {}


def schema(name: str, version: int, arrays: dict[str, str], meta: dict[str, str]) -> Schema:
    s = Schema(name, version, arrays, meta)
    SCHEMAS[name] = s
    return s


EPISODE = schema(
    "episode", 1,
    arrays={
        "frames/<camera>": "uint8 (T, H, W, 3) RGB at the configured resolution",
        "t_ns": "int64 (T,) camera frame times, strictly increasing",
        "joint_pos_rad": "float32 (T, J) joint positions at frame times (play only)",
        "joint_vel_rad_s": "float32 (T, J) joint velocities at frame times (play only)",
        "action": "float32 (T, A) action in force at each frame (play only)",
    },
    meta={
        "log_id": "sha256 of the raw log", "kind": "'play' or 'hand'", "cameras": "list of names",
        "width": "px", "height": "px", "fps": "mean frame rate, Hz", "joint_names": "list",
        "action_names": "list", "task": "hand demos: task name or null",
        "n_subtasks": "hand demos: subtask count or null", "source_format": "reader name",
        "source_px": "camera -> [W, H] as recorded", "topics": "role -> topic read", "n_frames": "T",
        "world": "hand demos: the simulated world variant it was recorded in (sim/worlds.py), from the demo's "
                 "metadata record; absent = the kitchen (optional)",
    },
)
GROUNDTRUTH = schema(
    "groundtruth", 1,
    arrays={
        "<name>": "float32 (T, D) topic /sim/<name> at the camera frame times (nearest sample); empty if no /sim/",
        "t_ns": "int64 (T,) the camera frame times (same as the episode's) (optional): absent if no /sim/",
        "task_id": "e.g. float32 (T, 1) index into meta.labels per frame; -1 = idle/none (optional)",
        "px/<camera>": "e.g. float32 (T, 2) projected gripper (play) or hand (hand) pixel, x right, y down",
        "visible/<camera>": "e.g. float32 (T, 1) 1 where that point is in view and unoccluded, else 0",
    },
    meta={"labels": "list of task names (from the 'sim' metadata record)", "scene": "dict: camera shift, ood, ...",
          "names": "list of the <name> arrays", "log_id": "sha256 of the raw log", "camera": "frame-time camera"},
)
POINT = schema(
    "point", 1, arrays={},
    meta={"frame": "query frame index (middle frame by default)",
          "x_px": "float, image-extent convention: pixel i covers [i, i+1) (as sim.cameras.project, Rerun)",
          "y_px": "float, same convention", "camera": "camera name", "backend": "pointer backend",
          "prompt": "text prompt or null", "kind": "'play' | 'hand'", "width": "px", "height": "px",
          "appearance": "colour model for the tracker's snap (colour pointer) or null",
          "n_frames": "T of the episode", "note": "how the backend found the point, e.g. 'blob area 21 px'"},
)
TRACK = schema(
    "track", 1,
    arrays={"xy_px": "float32 (T, 2) pixel track (point's convention), lost frames filled by interpolation",
            "visible": "bool (T,) false where the tracker lost the point (before filling)"},
    meta={"camera": "name", "width": "px", "height": "px", "query_frame": "int", "backend": "name",
          "fill": "how lost frames were filled", "kind": "'play' | 'hand'", "n_lost": "frames not visible",
          "log_id": "sha256 of the raw log (from the episode)"},
)
SEGMENT = schema(
    "segment", 1,
    arrays={"bounds": "int64 (S, 2) [start, end) frame windows covering the log"},
    meta={"method": "'velocity' | 'acceleration' | 'even'", "epsilon": "threshold with unit (play) or null",
          "n_subtasks": "hand: pieces", "kind": "'play' | 'hand'", "n_frames": "T",
          "task": "hand: the demo's task from its metadata, or null",
          "min_len_steps": "play: shortest segment kept, frames (shorter ones merge into a neighbour)"},
)
PATHS = schema(
    "paths", 1,
    arrays={"rel_xy": "float32 (N, 2) p_t = (x[t+1]-x[t], y[t+1]-y[t]) / (W, H), all segments packed",
            "offsets": "int64 (S+1,) segment s is rel_xy[offsets[s]:offsets[s+1]]",
            "bounds": "int64 (S, 2) the segments' [start, end) frame windows"},
    meta={"normalised_by": "[W, H] px", "kind": "'play' | 'hand' (from the track)", "camera": "the track's camera"},
)
EMBED = schema(
    "embedding", 1,
    arrays={"emb": "float32 (T, D) per-frame embedding of the tracking camera"},
    meta={"backend": "name", "pooling": "'cls' | 'mean' | 'grid' (layout)", "camera": "name", "dim": "D",
          "preprocess": "resize / normalisation used", "kind": "'play' | 'hand' (from the episode)"},
)
TOUCH = schema(
    "touch", 3,
    arrays={"hist": "float32 (S, D) per sub-trajectory: colours around its contact point, read in its first frame "
                    "(the wide window's D0 = 2 N_HUE + 1 bins, then sqrt(tip_weight) x the tip window's, if any)",
            "contact": "int64 (S,) each sub-trajectory's contact frame (its lowest image point in its second half)",
            "xy_px": "float32 (S, 2) the effector's image position at the contact frame",
            "moved": "float32 (S,) in [0, 1]: 1 - cos of the colours at the tip point in the first and the last frame",
            "left": "int64 (S,) where the tip colour stayed, the colour bin that left the tip point from the first to the "
                    "last frame instead (stages/touch.py STAY_MAX); -1 = none"},
    meta={"sigma_px": "Gaussian window, px at 128 px", "tip_sigma_px": "the tip window's, px at 128 px",
          "moved_sigma_px": "the window ``moved`` compares, px at 128 px",
          "tip_weight": "0 = no tip window", "tip_offset_px": "(dx, dy) px at 128 px, tracked point -> tip",
          "camera": "the track's camera", "dim": "D",
          "kind": "'play' | 'hand' (from the track)"},
)
GOAL = schema(
    "goal", 2,
    arrays={"target_px": "float32 (T, 2) (play only) the goal cue at every frame, (x, y) / image size "
                         "(pipeline/policy/goal.py)"},
    meta={"goal": "'touch_colour'", "kind": "'play' | 'hand' (from touch)", "camera": "the touch stage's camera",
          "colour_bin": "hand: the objects.colour_bins bin to locate at evaluation (optional)",
          "source": "goal_vote: 'retrieved' (the retrieved play segments' vote) | 'own' (the demo's tip colour) (optional)",
          "votes": "goal_vote: {bin: summed retrieval weight} (optional)",
          "cue": "'piece' | 'centroid' ([stages.goal] cue: the colour's piece nearest a point, or all of it)",
          "anchor": "hand, cue 'piece': (x, y) / image size, the piece of colour_bin to locate is the one "
                    "nearest it (the demo's tip point; goal_vote: its retrieved play segments' cues) (optional)",
          "colour": "'left' = [stages.goal] colour read the colour that left the tip point (absent: the tip's) (optional)",
          "missing": "goal_vote: 'anchor' = the cue points at the anchor where colour_bin is not in view; 'next' = "
                     "at the first of runners_up in view, else the anchor (absent: the image centre) (optional)",
          "runners_up": "goal_vote, missing 'next': the vote's other bins, best first (optional)",
          "cue_jpeg": "goal_vote: the JPEG quality the first frame goes through before colour_bin is located "
                      "(absent: none) (optional)",
          "between": "play, [stages.goal] between = 'next': pause frames carry the next sub-trajectory's cue "
                     "(absent: the tracked point) (optional)",
          "place": "play, [stages.goal] place = 'release': a pick-and-place's frames from the grasp on point where "
                   "the gripper opened (absent: the picked object's cue) (optional)",
          "gripper_dim": "play, with place: the action channel read as the gripper command (optional)",
          "subgoals": "goal_vote with a sequence: [{colour_bin, source, anchor, runners_up}] one cue per hand sub-trajectory, "
                      "the first = colour_bin's (optional)",
          "sequencer": "goal_vote with a sequence: {kind, rule fields} when the cue moves to the next subgoal "
                       "(pipeline/policy/sequencer.py) (optional)"},
)
INDEX_PART = schema(
    "index_part", 4,
    arrays={"rel_xy": "float32 (N, 2) one play log's packed segment paths", "path_offsets": "int64 (S+1,)",
            "bounds": "int64 (S, 2) [start, end) frames", "emb_first": "float32 (S, D)",
            "emb_last": "float32 (S, D)",
            "emb_contact": "float32 (S, D) each segment's contact frame: its lowest image point in its second half (retrieval/visual.py)",
            "touched": "float32 (S, D2) the touch stage's histograms, when it is an input (optional)",
            "moved": "float32 (S,) the touch stage's first-to-last-frame colour change, when it is an input (optional)",
            "frame_emb": "float32 (T, D) every frame (STRAP)",
            "rs_xy": "float32 (M, 2) the paths resampled every resample_step of arc (optional)",
            "rs_offsets": "int64 (S+1,) segment s is rs_xy[rs_offsets[s]:rs_offsets[s+1]] (optional)",
            "rs_frame_of": "int64 (M, 2) original steps [from, to) each resampled step spans (optional)"},
    meta={"digest": "sha256 over the arrays", "n_segments": "S", "n_transitions": "N", "dim": "D",
          "resample_step": "arc-length step of rs_xy, image units (0 = none)"},
)
INDEX = schema(
    "index", 2,
    arrays={},
    meta={"log_ids": "list of play log ids, sorted", "parts": "log id -> its index_part object id",
          "n_logs": "L"},
)
RETRIEVED = schema(
    "retrieved", 1,
    arrays={"log_index": "int32 (K,) index into meta.log_ids", "window": "int64 (K, 2) [start, end) frames",
            "cost": "float64 (K,) S-DTW cost", "weight": "float64 (K,) in [0.01, 100]",
            "query": "int32 (K,) hand sub-trajectory index that matched",
            "query_window": "int64 (Q, 2) [start, end) frames of each hand sub-trajectory",
            "segment": "int64 (K,) play segment index in the index (bounds in the index artefact)"},
    meta={"log_ids": "list", "method": "retrieval method", "k": "int", "m": "int", "task": "demo task",
          "weights": "how weights were normalised", "n_candidates": "candidates scored before top K"},
)
TRAINSET = schema(
    "trainset", 1,
    arrays={"log_index": "int32 (K,) index into meta.log_ids", "window": "int64 (K, 2) [start, end) frames",
            "weight": "float64 (K,) retrieval weight of each window"},
    meta={"log_ids": "sorted play log ids the windows come from (only those)", "task": "demo task or null",
          "method": "retrieval method"},
)
POLICY = schema(
    "policy", 1,
    arrays={"<param>": "float32 tensors of the state dict (safetensors): kind base/full = every tensor of "
                       "ChunkPolicy; kind adapter = only the LoRA tensors (*.lora_a (r, in), *.lora_b (out, r))"},
    meta={"config": "PolicyConfig as dict (pipeline/policy/config.py)",
          "norm": "proprio_mean/std (J,), action_mean/std (A,) of the play data",
          "kind": "'base' (pretrained) | 'adapter' (LoRA only, needs its base) | 'full' (trained without pretraining)",
          "train": "training summary (steps, steps_planned, seconds, ended_by: 'steps' | 'max_seconds', "
                   "capped, threads, seed, loss_first/last, loss_curve, device)",
          "lora": "adapter: {rank, alpha} (optional)", "base_digest": "adapter: sha256 of the base's tensors (optional)",
          "task": "adapter/full: demo task (optional)", "retrieval": "adapter/full: retrieval method (optional)",
          "weighting": "adapter/full: 'retrieval' | 'uniform' (optional)",
          "windows": "adapter/full: number of retrieved windows trained on (optional)",
          "goal": "{kind, camera} of the goal cue in proprio 'target_px' (pipeline/policy/goal.py) (optional)"},
)
OBS_TOKENS = schema(
    "obs_tokens", 1,
    arrays={"obs": "float32 (T, T_obs, D) the frozen base's observation tokens at every frame "
                   "(per view: appearance, colour-keypoint, keypoint tokens; then the proprio token)",
            "action": "float32 (T, A) action in force at each frame (the episode's)"},
    meta={"base_digest": "sha256 of the base policy's tensors the tokens were computed with",
          "log_id": "the play log", "n_obs_tokens": "T_obs", "d_model": "D", "threads": "torch CPU threads used"},
)
DEMO_TASK = schema(
    "demo_task", 1,
    arrays={},
    meta={"task": "name of the demonstrated task", "n_subtasks": "subtask count, or null",
          "world": "the simulated world the demo was recorded in, evaluated there; absent = the kitchen (optional)"},
)
EVALUATION = schema(
    "evaluation", 1,
    arrays={"success": "bool (n,) per trial", "progress": "float32 (n,) partial success in [0, 1]",
            "steps": "int32 (n,) steps run (a trial stops at success)",
            "rollout/<i>/frames/<camera>": "uint8 (T, S, S, 3) views of kept trial i (for Rerun)",
            "rollout/<i>/action": "float32 (T, A) actions of kept trial i",
            "rollout/<i>/cue": "float32 (T, 2) kept trial i's goal cue, (x, y) / size (a sequenced cue only) (optional)",
            "rollout/<i>/subtask": "int32 (T,) kept trial i's active sub-trajectory (a sequenced cue only) (optional)",
            "rollout/<i>/switch_signal": "float32 (T,) the sequencer's input, the arm's joint speed in rad/s (optional)",
            "seed": "int64 (n,) reset seed of each trial (paired across methods)",
            "diag/closest_xy_m": "float32 (n,) closest xy approach of the tool centre to the task's object, m (sim state, scoring only) (optional)",
            "diag/z_gap_m": "float32 (n,) tool-centre height above that point at the closest approach, m (optional)",
            "rival/<task>": "bool (n,) the task's group sibling <task> was done instead (affordances world) (optional)",
            "diag/done_step/<subtask>": "float32 (n,) the step a multi-step task's subtask detector fired at, -1 "
                                        "never (sim state, scoring only) (optional)",
            "switch_step": "int32 (n, M) the steps the goal cue's sequencer moved to the next sub-trajectory at, "
                           "-1 padded (policy side: observations only) (optional)"},
    meta={"task": "name", "method": "name", "trials": "n", "successes": "int",
          "subtasks": "subtask -> successes over the trials (cook)", "horizon": "steps at 5 Hz",
          "seeds": "[first, end) reset seeds", "execution": "'ensemble' | 'replay'",
          "demo_log": "log id of the hand demo whose task was evaluated, or null for a method that never "
                      "sees the demo (base, blind: evaluated per task, from ``demo_task``)",
          "replica": "fine-tune seed index k (trial seeds shifted by k * trials)",
          "goal_colour_bin": "the demo colour bin the goal cue located (pipeline/policy/goal.py), or null "
                             "for a policy without one",
          "finetune_seed": "the adapter's training seed, or null for base / blind",
          "train_capped": "True if the base or adapter hit its training time guard",
          "world": "the world rolled out in (the demo's); absent = the kitchen (optional)",
          "rivals": "group sibling task -> trials that did it instead (the demo swap) (optional)"},
)
REPORT = schema(
    "report", 1,
    arrays={"png": "uint8 (B,) PNG file bytes (optional)"},
    meta={"json": "the report's JSON", "markdown": "a Markdown table"},
)
