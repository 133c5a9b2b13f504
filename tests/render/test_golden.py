"""Golden images: known scenes rendered headless (llvmpipe) against tests/render/golden/*.png.

Regenerate with ``SINEWY_REGEN_GOLDEN=1 .venv/bin/python -m pytest tests/render/test_golden.py``.
"""

from __future__ import annotations

import pytest
import render_scenes as scenes

pytestmark = pytest.mark.gl


@pytest.mark.parametrize("name", ["scene_3d_hud", "scene_sprites", "scene_split_screen"])
def test_scene_matches_golden(name: str, golden, gl) -> None:
    golden(scenes.render_scene(getattr(scenes, name)), name)


def test_golden_comparison_catches_a_change(golden, gl) -> None:
    frame = scenes.render_scene(scenes.scene_sprites)
    frame[100:140, 100:160] = 255 - frame[100:140, 100:160]  # a visible defect
    with pytest.raises(AssertionError, match="scene_sprites"):
        golden(frame, "scene_sprites")
