"""Typed configs: dataclasses built from TOML dicts, rejecting unknown keys and bad types.

A stage's params are a frozen dataclass whose ``__post_init__`` rejects bad values, e.g.
``ConfigError("epsilon must be > 0, got -1")``. ``build(cls, mapping, where)`` turns a plain
mapping (from TOML or ``--set`` flags) into that dataclass, checking every key and type.
"""
from __future__ import annotations

import dataclasses
import tomllib
import types
import typing
from pathlib import Path
from typing import Any, Mapping

from pipeline.errors import ConfigError


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for a in args:
            if a is type(None):
                continue
            try:
                return _coerce(value, a, where)
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(f"{where}: {value!r} does not match {tp}")
    if origin is typing.Literal:
        if value not in args:
            raise ConfigError(f"{where} must be one of {list(args)}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} must be a table, got {value!r}")
        return build(tp, value, where)
    if origin in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where} must be a list, got {value!r}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                raise ConfigError(f"{where} must have {len(args)} items, got {len(value)}")
            return tuple(_coerce(v, a, f"{where}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
        inner = args[0] if args else Any
        out = [_coerce(v, inner, f"{where}[{i}]") for i, v in enumerate(value)]
        return tuple(out) if origin is tuple else out
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} must be a table, got {value!r}")
        kt, vt = args if args else (Any, Any)
        return {_coerce(k, kt, where): _coerce(v, vt, f"{where}.{k}") for k, v in value.items()}
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"{where} must be an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
        return value
    if isinstance(tp, type) and not isinstance(value, tp):
        raise ConfigError(f"{where} must be {tp.__name__}, got {value!r}")
    return value


def build(cls: type, mapping: Mapping[str, Any] | None, where: str = "") -> Any:
    """Build dataclass ``cls`` from ``mapping``; unknown keys and wrong types are ConfigErrors."""
    mapping = dict(mapping or {})
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise ConfigError(
            f"unknown key(s) {unknown} in [{where or cls.__name__}]; valid keys: {sorted(fields)}"
        )
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}" if where else k) for k, v in mapping.items()}
    try:
        return cls(**kwargs)
    except ConfigError as e:
        raise ConfigError(f"[{where or cls.__name__}] {e}") from None
    except (TypeError, ValueError) as e:
        raise ConfigError(f"[{where or cls.__name__}] {e}") from None


def to_dict(obj: Any) -> Any:
    """Dataclass -> plain JSON-able dict (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): to_dict(v) for k, v in obj.items()}
    return obj


def check(cond: bool, msg: str) -> None:
    """Use in ``__post_init__``: ``check(self.eps > 0, f"eps must be > 0, got {self.eps}")``."""
    if not cond:
        raise ConfigError(msg)


def load_toml(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    try:
        with p.open("rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"config file {p} not found. Fix: pass an existing --config FILE") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{p}: invalid TOML: {e}. Fix the syntax at that line") from None


def load_config_file(path: str | Path) -> dict[str, Any]:
    """A TOML config with its ``extends`` chain resolved into one plain mapping.

    A top-level ``extends = "demo.toml"`` (a path relative to the extending file) names the config
    this one starts from; the extending file's tables are deep-merged over it (``merge``), so it
    lists only what differs. Chains are allowed; a cycle or a missing file is a ConfigError naming
    the file. The merged mapping is validated as a whole by ``build``, so unknown keys still fail.
    """
    return _load_chain(Path(path), [])


def _load_chain(p: Path, chain: list[Path]) -> dict[str, Any]:
    if p.resolve() in chain:
        names = " -> ".join(str(c) for c in [*chain, p.resolve()])
        raise ConfigError(f"{chain[-1]}: extends cycle {names}. Fix: remove the extends that closes the loop")
    raw = load_toml(p)
    base = raw.pop("extends", None)
    if base is None:
        return raw
    if not isinstance(base, str):
        raise ConfigError(f"{p}: extends must be a file name (a string), got {base!r}. Fix: extends = \"demo.toml\"")
    base_path = p.parent / base
    if not base_path.is_file():
        raise ConfigError(f"{p}: extends {base!r}, but {base_path} does not exist. "
                          f"Fix: name a config relative to {p.parent}")
    return merge(_load_chain(base_path, [*chain, p.resolve()]), raw)


def parse_set(items: list[str]) -> dict[str, Any]:
    """``["stages.retrieve.k=10", "dataset.play=['a','b']"]`` -> nested dict (values parsed as TOML)."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"--set {item!r}: expected KEY=VALUE, e.g. stages.retrieve.k=10")
        key, raw = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw  # bare string
        node = out
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = value
    return out


def merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = merge(dict(out[k]), v)
        else:
            out[k] = v
    return out
