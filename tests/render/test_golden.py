"""Golden images: known scenes rendered headless (llvmpipe) against tests/render/golden/*.png.

Regenerate with ``SINEWY_REGEN_GOLDEN=1 .venv/bin/python -m pytest tests/render/test_golden.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
import render_scenes as scenes
from sinewy.core.app import App
from sinewy.render import Recorder, RenderPlugin

pytestmark = pytest.mark.gl


def render_scene(setup, frames: int = 2, headless: bool | None = True) -> np.ndarray:
    """The last of ``frames`` frames of the scene ``setup`` at scenes.SIZE."""
    app = App(plugins=[RenderPlugin(*scenes.SIZE, headless=headless)], headless=bool(headless))
    setup(app)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=frames)
    assert len(recorder.frames) == frames
    return recorder.frames[-1]


@pytest.mark.parametrize("name", ["scene_3d_hud", "scene_sprites", "scene_split_screen"])
def test_scene_matches_golden(name: str, golden, gl) -> None:
    golden(render_scene(getattr(scenes, name)), name)


def test_golden_comparison_catches_a_change(golden, gl) -> None:
    frame = render_scene(scenes.scene_sprites)
    frame[100:140, 100:160] = 255 - frame[100:140, 100:160]  # a visible defect
    with pytest.raises(AssertionError, match="scene_sprites"):
        golden(frame, "scene_sprites")
