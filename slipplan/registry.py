"""A name -> module registry that imports each module on first use (the variants of a layer).

The names are known without importing anything, so that validating a config or printing help
loads no compiled kernels and no scipy.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from types import ModuleType


class LazyRegistry(Mapping):
    """``registry[name]`` is the module ``package.names[name]``, imported the first time it is asked for.

    ``names`` (name -> module, relative to ``package``; its order is the registry's) is public: one
    entry of it registers a variant."""

    def __init__(self, package: str, names: dict[str, str]) -> None:
        self._package, self.names = package, names

    def __getitem__(self, name: str) -> ModuleType:
        return importlib.import_module(f"{self._package}.{self.names[name]}")

    def __contains__(self, name: object) -> bool:  # without importing the module
        return name in self.names

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)


def lazy_attributes(package: str, public: dict[str, str]):
    """A module ``__getattr__`` that loads each name of ``public`` (name -> module) on first use."""

    def __getattr__(name: str):
        if name not in public:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(public[name]), name)

    return __getattr__
