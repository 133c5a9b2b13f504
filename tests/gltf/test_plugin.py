"""The gltf plugin is found through the ``sinewy.plugins`` entry point and adds ``sinewy gltf``
to the engine's command line; its front-end, found through ``sinewy.frontends``, converts the
``.glb`` files of ``sinewy convert`` (the offline plugin's)."""

from __future__ import annotations

import argparse
import importlib.metadata
from pathlib import Path

import pytest
from gltf_build import Builder, triangle_scene
from sinewy.core.assets import load_asset
from sinewy.gltf.plugin import GltfPlugin
from sinewy.offline.plugin import OfflinePlugin


def test_discovered_through_its_entry_point() -> None:
    found = {e.name: e for e in importlib.metadata.entry_points(group="sinewy.plugins")}
    assert found["gltf"].load() is GltfPlugin
    assert found["gltf"].dist.name == "sinewy-gltf" == GltfPlugin.distribution


def test_its_commands(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2])
    glb = b.glb(tmp_path / "t.glb")
    parser = argparse.ArgumentParser(prog="sinewy")
    subparsers = parser.add_subparsers()
    GltfPlugin().sinewy_cli_commands(subparsers)
    OfflinePlugin().sinewy_cli_commands(subparsers)
    for args in (["gltf", "convert", str(glb), "-o", str(tmp_path / "a.snw")],
                 ["convert", str(glb), "-o", str(tmp_path / "b.snw")]):
        options = parser.parse_args(args)
        assert options.func(options) == 0
        assert load_asset(args[-1]).meshes[0].triangle_count == 1
    options = parser.parse_args(["gltf", "info", str(tmp_path / "missing.glb")])
    assert options.func(options) == 1
    assert capsys.readouterr().err.strip() == (f"error: {tmp_path / 'missing.glb'}: no such "
                                               "file, expected a .glb or .gltf file")
