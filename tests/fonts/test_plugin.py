"""FontsPlugin through the entry point, and what it needs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from sinewy.core.app import App
from sinewy.core.plugin import MissingPluginError
from sinewy.fonts import FontsPlugin, Texts


def test_discovered_through_the_entry_point() -> None:
    app = App(discover=True, headless=True)
    app.build()
    assert any(type(p) is FontsPlugin for p in app.plugins)
    assert isinstance(app.resource(Texts), Texts)
    listed = subprocess.run([Path(sys.executable).parent / "sinewy", "plugins"],
                            capture_output=True, text=True)
    line = next(x for x in listed.stdout.splitlines() if x.split()[:1] == ["fonts"])
    assert "sinewy-fonts" in line and "ok" in line


def test_needs_render() -> None:
    app = App([FontsPlugin()], headless=True)
    with pytest.raises(MissingPluginError, match="render"):
        app.build()
