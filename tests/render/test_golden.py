"""Golden images: known scenes rendered headless (llvmpipe) against tests/render/golden/*.png.

Regenerate with ``SINEWY_REGEN_GOLDEN=1 .venv/bin/python -m pytest tests/render/test_golden.py``.
"""

from __future__ import annotations

from pathlib import Path

import esper
import pytest
import render_scenes as scenes
from sinewy.render import Sprite
from sinewy.render.capture import load_png

pytestmark = pytest.mark.gl
GOLDEN = Path(__file__).parent / "golden"


@pytest.mark.parametrize("name", ["scene_3d_hud", "scene_sprites", "scene_split_screen"])
def test_scene_matches_golden(name: str, golden, gl) -> None:
    golden(scenes.render_scene(getattr(scenes, name)), name)


def test_golden_comparison_catches_a_change(gl) -> None:
    """Compared straight with the stored image (never through ``golden``, which rewrites the
    image when regenerating)."""
    frame = scenes.render_scene(scenes.scene_sprites)
    frame[100:140, 100:160] = 255 - frame[100:140, 100:160]  # a visible defect
    with pytest.raises(AssertionError, match="scene_sprites"):
        scenes.assert_similar(frame, load_png(GOLDEN / "scene_sprites.png"), "scene_sprites")


def test_golden_comparison_catches_one_missing_hud_sprite(gl) -> None:
    def without_one_sprite(app) -> None:
        scenes.scene_3d_hud(app)
        with app.use_world():
            sprites = [entity for entity, _ in esper.get_component(Sprite)]
            esper.delete_entity(sprites[3], immediate=True)

    frame = scenes.render_scene(without_one_sprite)
    with pytest.raises(AssertionError, match="scene_3d_hud"):
        scenes.assert_similar(frame, load_png(GOLDEN / "scene_3d_hud.png"), "scene_3d_hud")
