"""Lazy package exports (PEP 562): a package's public names, imported from their submodule
on first use, so importing the package does not load torch or Mitsuba."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping


def lazy_exports(namespace: dict, where: Mapping[str, Iterable[str]]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of a package that loads its names on first use.

    Args:
        namespace: the package's ``globals()``; its ``__all__`` must list exactly the names of
            ``where``.
        where: submodule name (relative to the package) -> the names it provides.
    Returns:
        ``(__getattr__, __dir__)``; a loaded name is cached in ``namespace``.
    """
    package = namespace["__name__"]
    module_of = {name: module for module, names in where.items() for name in names}
    if sorted(module_of) != sorted(namespace["__all__"]):
        raise ImportError(f"{package}: __all__ and the lazy exports differ: "
                          f"{sorted(set(module_of) ^ set(namespace['__all__']))}")

    def __getattr__(name: str) -> object:
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(module_of))

    return __getattr__, __dir__
