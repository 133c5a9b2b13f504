"""Fixtures shared by every package's tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # clip_error: the independent measure several packages'
# tests (and the benchmarks) use
SHARED = ROOT.parent / "shared"
FBX_DIR = SHARED / "assets" / "fbx"


@pytest.fixture(scope="session")
def fbx_dir() -> Path:
    """The shared real FBX files (../shared/assets/fbx); skips where that folder is absent."""
    if not FBX_DIR.is_dir():
        pytest.skip(f"shared FBX assets not found at {FBX_DIR} (../shared beside the project root)")
    return FBX_DIR
