"""The fbx plugin adds ``sinewy fbx`` to the engine's command line."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest
from sinewy.fbx.plugin import FbxPlugin


def test_sinewy_fbx_command(fbx_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    parser = argparse.ArgumentParser(prog="sinewy")
    FbxPlugin().sinewy_cli_commands(parser.add_subparsers())
    options = parser.parse_args(["fbx", "convert", str(fbx_dir / "assimp/box.fbx"), "-o",
                                 str(tmp_path / "box.snw")])
    assert options.func(options) == 0 and (tmp_path / "box.snw").is_file()
    options = parser.parse_args(["fbx", "info", str(tmp_path / "missing.fbx")])
    assert options.func(options) == 1
    assert capsys.readouterr().err.strip() == f"error: {tmp_path / 'missing.fbx'}: no such file"
    assert FbxPlugin.name == "fbx"
