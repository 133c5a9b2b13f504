"""gltf test fixtures: the shared three.js files converted once per session."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from sinewy.core.assets import Asset, load_asset

# The shared helper (gltf_build) is imported by name from this folder.
sys.path.insert(0, str(Path(__file__).resolve().parent))
THREEJS = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "gltf" / "threejs"


@pytest.fixture(scope="session")
def threejs_dir() -> Path:
    """The shared three.js example files and their reference poses; skips when absent."""
    if not THREEJS.is_dir():
        pytest.skip(f"shared glTF files not found at {THREEJS} (../shared beside the project)")
    return THREEJS


@pytest.fixture(scope="session")
def converted_gltf(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Asset]:
    """``converted_gltf(path, max_error_mm=..., quantise=...)``: the file through the
    converter with its corner map, loaded back from its .snw (once per option set)."""
    from sinewy.gltf import convert_file

    folder = tmp_path_factory.mktemp("gltf-snw")
    cache: dict[tuple, Asset] = {}

    def convert(path: Path, *, max_error_mm: float = 0.0, quantise: bool = False) -> Asset:
        key = (str(path), max_error_mm, quantise)
        if key not in cache:
            out = folder / f"{path.stem}-{max_error_mm}-{int(quantise)}.snw"
            convert_file(path, out, max_error_mm=max_error_mm, quantise=quantise,
                         corner_map=True)
            cache[key] = load_asset(out)
        return cache[key]

    return convert
