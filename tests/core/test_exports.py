"""``exports``: the lazy package namespace, and its refusal of a name that is also a module."""

from __future__ import annotations

import sys

import pytest
from sinewy.core.exports import exports


def test_an_exported_name_that_is_a_module_name_is_refused() -> None:
    """Importing ``pkg.camera`` sets the attribute ``pkg.camera`` to the module, so an exported
    ``camera`` (a function of that name) would turn into the module after the first import of
    any name from it: the mapping is refused when the package is made."""
    with pytest.raises(ValueError, match=r"^sinewy.demo: exported names \['camera'\] are also "
                                         r"its module names$"):
        exports("sinewy.demo", {"camera": ["Camera3D", "camera"]})
    with pytest.raises(ValueError, match=r"exported names \['light', 'mesh'\]"):
        exports("sinewy.demo", {"mesh": ["light"], "light": ["mesh"]})


def test_names_load_their_module_on_first_use(tmp_path, monkeypatch) -> None:
    package = tmp_path / "lazydemo"
    package.mkdir()
    (package / "__init__.py").write_text(
        "from sinewy.core.exports import exports\n"
        "__getattr__, __dir__, __all__ = exports(__name__, {'shapes': ['Box', 'sphere_area']})\n")
    (package / "shapes.py").write_text("class Box: pass\n"
                                       "def sphere_area(r): return 4 * 3.14159 * r * r\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import lazydemo

    assert "lazydemo.shapes" not in sys.modules and lazydemo.__all__ == ["Box", "sphere_area"]
    assert lazydemo.sphere_area(1.0) == pytest.approx(12.56636)
    assert "lazydemo.shapes" in sys.modules and lazydemo.Box.__name__ == "Box"
    with pytest.raises(AttributeError, match="module 'lazydemo' has no attribute 'Cone'"):
        lazydemo.Cone  # noqa: B018
    sys.modules.pop("lazydemo.shapes")
    sys.modules.pop("lazydemo")
