"""The artefact container: named numpy arrays + JSON metadata, serialised as safetensors.

No pickle: safetensors holds only raw tensors and a string->string header, so an artefact from
someone else cannot run code when loaded. ``meta`` is stored as canonical JSON under the
header key ``__meta__``; ``schema`` and ``version`` name the layout in ``schemas/layouts.py``.

Conventions for every artefact (stated once, here):
- index windows are ``[start, end)`` -- END INDICES ARE EXCLUSIVE everywhere;
- units are in array names (``t_ns``, ``xy_px``, ``joint_vel_rad_s``);
- images are RGB uint8, (T, H, W, 3).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.errors import StoreError


def canonical_json(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


@dataclass
class Artefact:
    schema: str  # layout name, see schemas/layouts.py
    version: int  # layout version
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    def to_bytes(self) -> bytes:
        from safetensors.numpy import save

        for k, a in self.arrays.items():
            if not isinstance(a, np.ndarray) or a.dtype == object:
                raise TypeError(f"artefact array {k!r} must be a numeric numpy array, got {type(a)}")
        header = {"__meta__": canonical_json({"schema": self.schema, "version": self.version, "meta": self.meta})}
        arrays = {k: np.ascontiguousarray(v) for k, v in self.arrays.items()}
        if not arrays:  # safetensors needs at least the header; keep one empty marker
            arrays = {"__empty__": np.zeros((0,), np.uint8)}
        return save(arrays, metadata=header)

    @classmethod
    def from_bytes(cls, data: bytes, where: str = "artefact") -> "Artefact":
        from safetensors.numpy import load

        try:
            arrays = load(data)
            n = int.from_bytes(data[:8], "little")
            header = json.loads(data[8 : 8 + n])
            info = json.loads(header["__metadata__"]["__meta__"])
        except Exception as e:  # noqa: BLE001 - any decode failure means a bad object
            raise StoreError(f"{where}: not a valid artefact ({e}). Fix: run `hand store verify`") from None
        arrays.pop("__empty__", None)
        return cls(info["schema"], int(info["version"]), arrays, info["meta"])

    def require(self, schema: str, min_version: int = 1) -> "Artefact":
        if self.schema != schema or self.version < min_version:
            raise StoreError(
                f"expected artefact {schema} v>={min_version}, got {self.schema} v{self.version}"
            )
        return self
