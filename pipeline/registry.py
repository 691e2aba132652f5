"""Name -> factory registries for backends (trackers, embedders, pointers, log readers...)."""
from __future__ import annotations

from typing import Callable, Generic, Iterator, TypeVar

from pipeline.errors import RegistryError

T = TypeVar("T")


class Registry(Generic[T]):
    """A named registry. Duplicate names are errors; unknown names list the known ones."""

    def __init__(self, kind: str):
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        def deco(obj: T) -> T:
            self.add(name, obj)
            return obj

        return deco

    def add(self, name: str | T, obj: T | None = None) -> T:
        """``add(name, obj)``, or ``add(obj)`` for objects with a ``.name``."""
        if obj is None:
            name, obj = name.name, name  # type: ignore[union-attr]
        if name in self._items:
            raise RegistryError(f"duplicate {self.kind} name {name!r}; pick another name")
        self._items[name] = obj
        return obj

    def get(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            known = ", ".join(sorted(self._items)) or "(none registered)"
            raise RegistryError(f"unknown {self.kind} {name!r}; known: {known}") from None

    def names(self) -> list[str]:
        return sorted(self._items)

    def __contains__(self, name: str) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._items))
