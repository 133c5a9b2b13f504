"""Fonts test fixtures: the test font maker on the path, a headless render check, and golden
images compared strictly (llvmpipe draws these frames identically run to run)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))  # fontmaker, text_scenes
GOLDEN = HERE / "golden"
REGENERATE = os.environ.get("SINEWY_REGEN_GOLDEN") == "1"
# A frame passes when no pixel has a channel off by more than PIXEL_THRESHOLD and the mean
# absolute difference is at most MEAN_TOLERANCE: one missing glyph fails it.
PIXEL_THRESHOLD = 24
MEAN_TOLERANCE = 0.05


def assert_golden(frame: np.ndarray, name: str, *, regenerate: bool = REGENERATE) -> None:
    """Compare ``frame`` with tests/fonts/golden/<name>.png; SINEWY_REGEN_GOLDEN=1 rewrites it
    (unless ``regenerate=False``: a frame that must not become the golden one)."""
    from sinewy.render.capture import load_png, save_png

    path = GOLDEN / f"{name}.png"
    if regenerate:
        save_png(frame, path)
        return
    assert path.exists(), f"{path} is missing: run with SINEWY_REGEN_GOLDEN=1 to create it"
    expected = load_png(path)
    assert frame.shape == expected.shape, f"{name}: shape {frame.shape}, not {expected.shape}"
    diff = np.abs(frame.astype(np.int16) - expected.astype(np.int16))
    off = int((diff.max(axis=2) > PIXEL_THRESHOLD).sum())
    assert off == 0 and diff.mean() <= MEAN_TOLERANCE, (
        f"{name}: {off} pixels off by more than {PIXEL_THRESHOLD} (tolerance 0), mean abs diff "
        f"{diff.mean():.4f} (tolerance {MEAN_TOLERANCE})"
    )


@pytest.fixture
def golden():
    """``golden(frame, name)``: compare with (or regenerate) tests/fonts/golden/<name>.png."""
    return assert_golden
