"""Fixtures shared by every package's tests."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

# Helpers shared by several packages' tests (and the benchmarks) are imported by name from here:
# campaign (fuzz settings), reference_frames, clip_error (the independent measure of clips).
sys.path.insert(0, str(Path(__file__).resolve().parent))

from campaign import LONG, SEED
from project_paths import FBX_DIR, FEATURES_DIR


@pytest.fixture(scope="session", autouse=True)
def _no_user_files(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """No test reads or writes the user's own files: the hi-score and key bindings of the
    games live in a folder of this run (a test may name its own)."""
    folder = tmp_path_factory.mktemp("user")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("INVADERS_HISCORE", str(folder / "hiscore.json"))
        patch.setenv("XDG_DATA_HOME", str(folder / "data"))
        patch.setenv("XDG_CONFIG_HOME", str(folder / "config"))
        yield


@pytest.fixture(scope="session")
def headless() -> None:
    """Skips where no headless EGL OpenGL 4.3 context can be made."""
    import moderngl

    try:
        moderngl.create_standalone_context(backend="egl", require=430).release()
    except Exception as exc:
        pytest.skip(f"no headless EGL OpenGL 4.3 context here: {exc}")


@pytest.fixture(scope="session")
def fbx_dir() -> Path:
    """The shared real FBX files (../shared/assets/fbx); skips where that folder is absent."""
    if not FBX_DIR.is_dir():
        pytest.skip(f"shared FBX assets not found at {FBX_DIR} (../shared beside the project root)")
    return FBX_DIR


@pytest.fixture(scope="session")
def features_dir() -> Path:
    """The shared reference cases of converter features (../shared/assets/fbx-features)."""
    if not FEATURES_DIR.is_dir():
        pytest.skip(f"shared FBX feature cases not found at {FEATURES_DIR}")
    return FEATURES_DIR


def pytest_report_header() -> str:
    """Say which fuzz seed this run uses, so that a failure can be repeated."""
    size = "whole (SINEWY_LONG=1)" if LONG else "bounded (SINEWY_LONG=1 runs them whole)"
    return f"fuzz campaigns: {size}, seed {SEED} (SINEWY_SEED={SEED} repeats it)"
