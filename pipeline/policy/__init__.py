"""The policy: an ACT-like action-chunking transformer, LoRA adapters, datasets, training, rollouts.

Modules: ``config`` (PolicyConfig), ``model`` (ChunkPolicy), ``lora`` (adapters + freezing),
``data`` (samples from episodes and retrieved windows), ``train`` (the loop), ``io``
(policy artefacts <-> modules, safetensors only), ``rollout`` (chunk execution in the world).
"""
