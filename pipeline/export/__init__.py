"""Outputs that leave the pipeline: videos, LeRobot datasets, deployable (merged, ONNX) policies."""
