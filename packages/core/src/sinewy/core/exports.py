"""The one rule for package modules: export the public names, import nothing until one is used.

Every ``sinewy.<name>/__init__.py`` is its docstring and one call::

    __getattr__, __dir__, __all__ = exports(__name__, {"camera": ["Camera2D", "Camera3D"]})

so ``from sinewy.render import Camera3D`` works, while ``import sinewy.render`` loads none of its
modules (PEP 562): a worker that only reads files never pays for GL, and importing one part never
pulls in the others.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def exports(package: str, modules: Mapping[str, Sequence[str]]
            ) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``__getattr__``, ``__dir__`` and ``__all__`` of ``package`` for the public ``names`` of
    each of its ``modules`` (``{module: [names]}``), each imported on first use."""
    home = {name: module for module, names in modules.items() for name in names}
    shadowed = sorted(set(home) & set(modules))
    if shadowed:  # importing the module would set the package attribute to it
        raise ValueError(f"{package}: exported names {shadowed} are also its module names")

    def __getattr__(name: str) -> Any:
        module = home.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def __dir__() -> list[str]:
        return sorted(home)

    return __getattr__, __dir__, sorted(home)
