"""One error root: every public exception class of every package is a ``SinewyError``, and
keeps its standard base (an engine ``ValueError`` is still caught by ``except ValueError``)."""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

import pytest
from sinewy.core.errors import SinewyError

ROOT = Path(__file__).resolve().parents[2]
MODULES = sorted(
    ".".join(path.relative_to(src).with_suffix("").parts)
    for src in ROOT.glob("packages/*/src") for path in src.rglob("sinewy/**/*.py")
    if path.name != "__main__.py")


def public_errors() -> list[type]:
    found = []
    for name in MODULES:
        module = importlib.import_module(name.removesuffix(".__init__"))
        found += [value for key, value in vars(module).items()
                  if inspect.isclass(value) and issubclass(value, BaseException)
                  and not issubclass(value, Warning) and value.__module__ == module.__name__
                  and not key.startswith("_")]
    return found


def test_every_engine_error_is_a_sinewy_error() -> None:
    errors = public_errors()
    assert len(errors) > 30
    outside = [f"{e.__module__}.{e.__qualname__}" for e in errors if not issubclass(e, SinewyError)]
    assert not outside, f"not SinewyError subclasses: {outside}"


@pytest.mark.parametrize(("module", "name", "standard"), [
    ("sinewy.core.assets.model", "AssetFormatError", ValueError),
    ("sinewy.core.paths", "MissingFileError", FileNotFoundError),
    ("sinewy.core.resources", "MissingResourceError", KeyError),
    ("sinewy.render.shader", "ShaderError", RuntimeError),
])
def test_errors_keep_their_standard_base(module: str, name: str, standard: type) -> None:
    error = getattr(importlib.import_module(module), name)
    assert issubclass(error, SinewyError) and issubclass(error, standard)
