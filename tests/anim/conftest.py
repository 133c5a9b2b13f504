"""Fixtures of the animation tests: converted shared FBX files (cached per session)."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from sinewy.core.assets import Asset, load_asset

sys.path.insert(0, str(Path(__file__).resolve().parent))  # playback_reference, for the tests
# render_scenes: the golden-image check and its tolerance, shared with the render tests
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "render"))


@pytest.fixture(scope="session")
def converted(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Asset]:
    """``converted(fbx_path, max_error_mm=..., quantise=...)``: the file through the converter,
    loaded back from its .snw with its corner map (each file and option set converted once per
    session)."""
    from sinewy.fbx.convert import convert_file

    folder = tmp_path_factory.mktemp("snw")
    cache: dict[tuple, Asset] = {}

    def convert(fbx: Path, *, max_error_mm: float = 0.1, quantise: bool = True) -> Asset:
        key = (str(fbx), max_error_mm, quantise)
        if key not in cache:
            out = folder / f"{fbx.stem}-{max_error_mm}-{int(quantise)}.snw"
            convert_file(fbx, out, max_error_mm=max_error_mm, quantise=quantise,
                         corner_map=True)
            cache[key] = load_asset(out)
        return cache[key]

    return convert


@pytest.fixture(scope="module")
def ctx():
    """A headless EGL OpenGL 4.3 context, current in the module's tests (skips without one)."""
    import moderngl

    try:
        context = moderngl.create_standalone_context(backend="egl", require=430)
    except Exception as exc:
        pytest.skip(f"no headless EGL OpenGL 4.3 context here: {exc}")
    with context:
        yield context
    context.release()
