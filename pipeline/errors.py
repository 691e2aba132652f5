"""One exception root for the whole project.

Every error a user can see is a ``HandError``. Each subclass carries the offending value and
its message says what to do about it, e.g.::

    LogError: play/ep_003.mcap: topic /joint_states, message #41 (t=1.200000000 s):
    timestamp is not after the previous one (1.200000000 s). Fix: re-record or re-stamp the log.
"""
from __future__ import annotations


class HandError(Exception):
    """Root of every error raised on purpose by this project."""

    exit_code = 1


class ConfigError(HandError):
    """A config file, a flag or a params value is wrong."""

    exit_code = 2


class RegistryError(HandError, KeyError):
    """An unknown or duplicate name in a registry."""

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class MissingExtraError(HandError, ImportError):
    """An optional dependency is not installed; the message names the extra."""

    def __init__(self, package: str, extra: str, purpose: str):
        self.package, self.extra = package, extra
        super().__init__(
            f"{purpose} needs the optional package '{package}'. "
            f"Fix: pip install -e '.[{extra}]'  (or: make install EXTRAS={extra})"
        )


class StoreError(HandError):
    """The store is missing, corrupt, or an object/record cannot be found."""


class StageError(HandError):
    """A stage failed on its input; wraps the cause with the stage and log."""


class LogError(HandError):
    """A raw log violates the log contract (see schemas/LOG_CONTRACT.md).

    Fields: ``path`` (file), ``topic``, ``index`` (message index on that topic), ``t_ns`` (log
    time), ``expected`` and ``fix``. Any may be None when it does not apply.
    """

    def __init__(
        self,
        path: str,
        problem: str,
        *,
        topic: str | None = None,
        index: int | None = None,
        t_ns: int | None = None,
        expected: str | None = None,
        fix: str | None = None,
    ):
        self.path, self.problem, self.topic, self.index, self.t_ns = path, problem, topic, index, t_ns
        self.expected, self.fix = expected, fix
        where = [str(path)]
        if topic is not None:
            where.append(f"topic {topic}")
        if index is not None:
            where.append(f"message #{index}")
        if t_ns is not None:
            where.append(f"t={t_ns // 10**9}.{t_ns % 10**9:09d} s")  # exact: float s lose ns at 1.7e18 ns
        msg = ": ".join([", ".join(where), problem])
        if expected:
            msg += f". Expected: {expected}"
        if fix:
            msg += f". Fix: {fix}"
        super().__init__(msg)


class DeployError(HandError):
    """An exported policy file, or the inputs given to its runtime, do not fit (pipeline/deploy/).

    Fields: ``path`` (the .onnx file), ``what`` (the input or metadata key), ``expected`` (what the
    file expects), ``got`` (what it was given)."""

    exit_code = 2

    def __init__(self, path: str, what: str, expected: str, got: str, fix: str | None = None):
        self.path, self.what, self.expected, self.got = str(path), what, expected, got
        msg = f"{path}: {what}: expected {expected}, got {got}"
        super().__init__(msg + (f". Fix: {fix}" if fix else ""))
