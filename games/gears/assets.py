"""The hero's asset: ``assets/RobotExpressive.glb`` converted at start-up (sinewy-gltf) into
the user's cache, once per content (``$XDG_CACHE_HOME/sinewy/gears``; the converter's own
cache check makes a later start read it back). The animation graphs are ``hero.graph.toml``
and ``enemy.graph.toml`` beside this module."""

from __future__ import annotations

import os
from pathlib import Path

from sinewy.core import App
from sinewy.core.errors import SinewyError

ROBOT = "assets/RobotExpressive.glb"
SCALE = 0.4  # the robot is 4.5 units tall: 1.8 m


def cache_folder(environ: dict[str, str] | None = None) -> Path:
    """Where the converted robot is kept: ``$XDG_CACHE_HOME/sinewy/gears``."""
    environ = os.environ if environ is None else environ
    base = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "sinewy" / "gears"


def robot_snw(app: App) -> Path:
    """The converted robot (converting it when the cache lacks it or it changed)."""
    try:
        from sinewy.gltf.convert import convert_file
    except ImportError:
        raise SinewyError("gears: the hero is a glTF file, converted at start-up by "
                          "sinewy-gltf: pip install sinewy-gltf") from None
    source = app.resolve_path(ROBOT, what="the hero's glTF file")
    out = cache_folder() / "RobotExpressive.snw"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SinewyError(f"gears: cannot make the cache folder {out.parent}: {exc}") from None
    convert_file(source, out, use_cache=True)
    return out
