"""The exported policy on a robot, without torch: onnxruntime, numpy and opencv only (docs/deploy.md).

``Policy.load("policy.onnx")`` reads the file's metadata (``metadata.Metadata``); ``reset(first_frames)``
locates the goal cue, ``act(frames, joint_pos, joint_vel)`` is one control step. Importing this
package imports no torch (tests/deploy/test_runtime.py checks it).
"""
from pipeline.deploy.metadata import FORMAT_VERSION, Metadata, read_metadata
from pipeline.deploy.runtime import ObsActor, Policy

__all__ = ["FORMAT_VERSION", "Metadata", "ObsActor", "Policy", "read_metadata"]
