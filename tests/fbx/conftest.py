"""fbx test settings: ``@pytest.mark.slow`` tests run only when SINEWY_LONG=1."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
# The shared helpers (fbx_playback) are imported by name from this folder.
sys.path.insert(0, str(HERE))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if os.environ.get("SINEWY_LONG") == "1":
        return
    skip = pytest.mark.skip(reason="long run: set SINEWY_LONG=1")
    for item in items:
        if "slow" in item.keywords and HERE in item.path.resolve().parents:
            item.add_marker(skip)
