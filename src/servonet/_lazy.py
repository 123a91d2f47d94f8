"""Lazy re-exports for subpackages whose members import torch or onnxruntime.

``servonet.schemas.register_all`` imports every subpackage's ``config`` module
for every CLI; a package ``__init__`` that imported its heavy members eagerly
would make ``servonet-data check`` pay for torch. Packages declare their
public names with :func:`lazy_exports` instead (PEP 562).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, exports: Mapping[str, str]
) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for a package.

    Args:
        package: the package's ``__name__``.
        exports: public name -> module that defines it.

    Returns:
        ``(__all__, __getattr__, __dir__)``; each name is imported on first
        access and then cached in the package's namespace.
    """
    names = sorted(exports)

    def __getattr__(name: str) -> Any:  # noqa: N807 - PEP 562's module __getattr__, installed by the package
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(exports[name]), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:  # noqa: N807 - PEP 562's module __dir__, installed by the package
        return sorted(set(names) | set(vars(sys.modules[package])))

    return names, __getattr__, __dir__
