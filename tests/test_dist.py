"""``make dist`` builds the wheels a PyPI user installs: installed (not the workspace) into a
fresh venv, ``pip install sinewy[fbx]`` plays invaders, converts an FBX and shows a character,
all headless, so the package data (shaders, the pixel font, key maps) ships in the wheels."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from project_paths import FBX_DIR

ROOT = Path(__file__).resolve().parents[1]
UV = ROOT / "build" / "tools" / "bin" / "uv"
CHARACTER = FBX_DIR / "ufbx" / "maya_kenney_character_7700_binary.fbx"
pytestmark = pytest.mark.gl


def sh(*args, **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=600,
                          **kwargs)
    assert done.returncode == 0, (args, done.stdout[-2000:], done.stderr[-3000:])
    return done


@pytest.fixture(scope="module")
def wheels(tmp_path_factory) -> Path:
    if not UV.exists():
        pytest.fail(f"{UV} is missing: `make venv` installs it")
    out = tmp_path_factory.mktemp("dist")
    sh("make", "-s", f"DIST={out}", "dist", cwd=ROOT)
    return out


def test_every_distribution_builds_a_wheel_with_its_metadata(wheels: Path) -> None:
    built = {p.name.split("-")[0].replace("_", "-") for p in wheels.glob("*.whl")}
    workspace = {p.parent.name for p in (ROOT / "packages").glob("*/pyproject.toml")}
    assert built == {"sinewy" if n == "sinewy" else f"sinewy-{n}" for n in workspace}
    assert {p.name.split("-")[0] for p in wheels.glob("*.tar.gz")} == \
        {p.name.split("-")[0] for p in wheels.glob("*.whl")}
    for wheel in wheels.glob("*.whl"):
        with zipfile.ZipFile(wheel) as archive:
            meta = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
            text = archive.read(meta).decode()
        for field in ("License-Expression: MIT", "Requires-Python: >=3.11", "Summary: "):
            assert field in text, f"{wheel.name}: no {field!r} in its METADATA"
        assert "Description-Content-Type: text/markdown" in text, f"{wheel.name}: no readme"


def test_package_data_ships_in_the_wheels(wheels: Path) -> None:
    """Every file beside the modules (shaders, fonts, key maps, py.typed) is inside its wheel."""
    checked = 0
    for folder in sorted((ROOT / "packages").glob("*/src")):
        data = {p.relative_to(folder).as_posix() for p in folder.rglob("*")
                if p.is_file() and p.suffix != ".py" and "__pycache__" not in p.parts}
        if not data:
            continue
        name = folder.parent.name
        wheel = next(wheels.glob(f"sinewy_{name}-*.whl"))
        with zipfile.ZipFile(wheel) as archive:
            missing = data - set(archive.namelist())
        assert not missing, f"{wheel.name} lacks {sorted(missing)}"
        checked += len(data)
    assert checked > 8  # py.typed per package, the anim and render shaders


def test_pip_install_sinewy_plays_converts_and_views(wheels: Path, tmp_path: Path) -> None:
    env = {**os.environ, "UV_PYTHON_DOWNLOADS": "never", "VIRTUAL_ENV": "",
           "INVADERS_HISCORE": str(tmp_path / "hiscore.json"),
           "XDG_CONFIG_HOME": str(tmp_path / "config"), "XDG_CACHE_HOME": str(tmp_path / "cache")}
    env.pop("UV_PROJECT_ENVIRONMENT", None)
    venv = tmp_path / "venv"
    sh(UV, "venv", "-q", "--python", sys.executable, venv, env=env)
    sh(UV, "pip", "install", "-q", "--python", venv / "bin" / "python", "--find-links", wheels,
       "--no-sources", "sinewy[fbx]", env=env)
    sinewy = venv / "bin" / "sinewy"
    where = sh(venv / "bin" / "python", "-c", "import sinewy.render, sinewy.anim, sys; "
               "print(sinewy.render.__path__[0], sinewy.anim.__path__[0])", env=env).stdout
    assert str(ROOT) not in where, f"the venv imports the workspace, not the wheels: {where}"
    listed = sh(sinewy, "plugins", env=env).stdout
    for plugin in ("anim", "audio", "collision", "core", "fbx", "fonts", "gltf", "input", "offline",
                   "profile", "render"):
        assert f"\n{plugin} " in listed, listed
    played = sh(sinewy, "run", ROOT / "games" / "invaders", "--headless", "--frames", "120",
                cwd=tmp_path, env=env).stdout
    assert "120 frames" in played, played
    if not CHARACTER.is_file():
        pytest.skip(f"the shared character {CHARACTER} is absent: install, plugins and the "
                    "game were checked; converting and viewing were not")
    snw = tmp_path / "hero.snw"
    sh(venv / "bin" / "sinewy-fbx", "convert", CHARACTER, "-o", snw, env=env)
    assert snw.stat().st_size > 0
    gif = tmp_path / "hero.gif"
    shown = sh(sinewy, "view", snw, "--frames", "30", "--size", "160x120", "--record", gif,
               env=env).stdout
    assert gif.stat().st_size > 0 and "30 frames" in shown, shown
