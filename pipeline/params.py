"""What of a stage's params enters its run key: the shared fields, the selected backend's, weights by content.

A params dataclass with several backends declares which fields each backend owns::

    BACKEND_FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {"lk": ("win_px", ...), "cotracker3": (...)}
    WEIGHT_FIELDS: ClassVar[tuple[str, ...]] = ("cotracker_ckpt",)  # paths identified by content

Fields no backend owns are shared. ``key_params`` drops every field owned by a backend that is
not selected (editing the Molmo prompt leaves the colour pointer's key alone) and replaces each
weights path by the sha256 of its files (replacing the weights recomputes, moving them does not).
The TOML keys stay flat (``[stages.point] prompt_play = ...``). A field listed in ``FROM_STAGES``
(``{"effector": "point"}``) is filled from another stage's section (``from_stages``). ``backend_view`` is what a stage
hands its backend: only the shared and the backend's own fields, so a backend that read another
backend's field (which would not be in the key) fails loudly instead of caching wrongly.

A field added to a stage after stores were built can say which value means "as before"::

    KEY_NEUTRAL: ClassVar[dict[str, Any]] = {"cue_jpeg": 0}

While it holds that value it stays out of the run key, so adding it does not re-run the stage in
every existing store; any other value enters the key as usual.
"""
from __future__ import annotations

import dataclasses
import typing
from pathlib import Path
from typing import Any, Callable

from pipeline.errors import ConfigError

Digest = Callable[[Path], str]  # path -> sha256 hex of its bytes (a folder: of its files' names and bytes)


def backend_fields(cls: type) -> dict[str, tuple[str, ...]]:
    return dict(getattr(cls, "BACKEND_FIELDS", {}))


def weight_fields(cls: type) -> tuple[str, ...]:
    return tuple(getattr(cls, "WEIGHT_FIELDS", ()))


def owners(cls: type, name: str) -> tuple[str, ...]:
    """The backends that own field ``name`` (several may read one field), or () for a shared field."""
    return tuple(b for b, fs in backend_fields(cls).items() if name in fs)


def owner(cls: type, name: str) -> str | None:
    """The backend(s) that own field ``name``, as one label ("layout/objects"), or None for a shared field."""
    return "/".join(owners(cls, name)) or None


def selected_fields(cls: type, backend: str | None) -> list[str]:
    """Shared fields plus those of ``backend``, in declaration order."""
    return [f.name for f in dataclasses.fields(cls) if not owners(cls, f.name) or backend in owners(cls, f.name)]


def key_params(cls: type, params: dict[str, Any], digest: Digest) -> dict[str, Any]:
    """The part of ``params`` (plain JSON of a ``cls``) that a run key covers."""
    neutral = dict(getattr(cls, "KEY_NEUTRAL", {}))
    params = {k: v for k, v in params.items() if not (k in neutral and v == neutral[k])}
    if not backend_fields(cls) and not weight_fields(cls):
        return params
    keep = selected_fields(cls, params.get("backend"))
    out = {k: params[k] for k in keep if k in params}
    for name in weight_fields(cls):
        if name in out and out[name]:
            path = Path(out[name]).expanduser()
            if not path.exists():
                raise ConfigError(f"{cls.__name__}.{name} = {out[name]!r} does not exist. Fix: point it at the "
                                  f"local weights (a folder or file), or choose another backend")
            out[name] = "sha256:" + digest(path)  # by content: the path itself is not in the key
    return out


def from_stages(cls: type, params: dict[str, Any], section: Callable[[str], dict[str, Any]], where: str) -> dict[str, Any]:
    """``params`` (a ``cls`` section) with each field of ``cls.FROM_STAGES`` ({field: stage}) filled from
    that stage's section (``section(stage)``): the keys named like the field's dataclass's fields, so one
    setting (``[stages.point] hand_rgb``) reaches every stage that reads it and enters each one's run key."""
    out = dict(params)
    for name, stage in getattr(cls, "FROM_STAGES", {}).items():
        if name in out:
            raise ConfigError(f"[{where}] {name}: these values are [stages.{stage}]'s. Fix: set them there, "
                              f"not in [{where}]")
        sub = {f.name for f in dataclasses.fields(typing.get_type_hints(cls)[name])}
        out[name] = {k: v for k, v in section(stage).items() if k in sub}
    return out


class BackendView:
    """Read-only view of a params object limited to the shared fields and one backend's fields."""

    def __init__(self, params: Any, backend: str):
        object.__setattr__(self, "_p", params)
        object.__setattr__(self, "_backend", backend)
        object.__setattr__(self, "_names", set(selected_fields(type(params), backend)))

    def __getattr__(self, name: str) -> Any:
        if name in self._names:
            return getattr(self._p, name)
        who = owners(type(self._p), name)
        raise AttributeError(f"backend {self._backend!r} read {type(self._p).__name__}.{name}, which "
                             f"{'belongs to backend ' + ' and '.join(map(repr, who)) if who else 'does not exist'}; it is not in this "
                             f"backend's run key. Fix: list it under BACKEND_FIELDS[{self._backend!r}]")

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("params are read-only")


def backend_view(p: Any) -> Any:
    return BackendView(p, p.backend) if backend_fields(type(p)) else p
