"""Text components in a running App: glyphs from the pool, reused as texts change over many
frames, given back when texts go, no allocation per frame, one draw per atlas, errors."""

from __future__ import annotations

import gc
import sys
from pathlib import Path

import esper
import numpy as np
import pytest
import text_scenes as scenes
from sinewy.core.app import Stage
from sinewy.fonts import Font, Glyph, Text, Texts
from sinewy.render import Camera2D, Renderer, Sprite, Sprites, SpriteSheet, Texture

pytestmark = pytest.mark.gl


def pool_rows(app, font: Font | None = None):
    """The sprite batch table of a font's pool."""
    return app.resource(Texts).pool(font or Font.default()).table


def live_glyphs(app) -> int:
    return sum(len(pool) for pool in app.resource(Texts).pools.values())


def test_a_score_changing_every_frame_reuses_its_glyphs(headless) -> None:
    app = scenes.text_app()
    app.spawn(Camera2D())
    score = Text("SCORE 0", position=(10, 200))
    app.spawn(score)
    seen: list[tuple[str, str, list[Glyph]]] = []

    def count(app) -> None:
        seen.append((score.text, "".join(g.char for g in score.glyphs), score.glyphs))
        score.text = f"SCORE {app.time.step * 37}"

    app.add_system(count, Stage.UPDATE)
    app.run(frames=40)
    pool = app.resource(Texts).pool(Font.default())
    made = {id(g) for g in pool.glyphs}
    for text, shown, glyphs in seen[1:]:  # each frame: the text laid out the frame before
        assert shown == text
        assert {id(g) for g in glyphs} <= made
    assert len(pool.glyphs) == 64  # grown once; "SCORE 1443" needs 10
    assert len(pool) == len(score.text) == len(score.glyphs)
    kept = score.glyphs[:7]
    assert all(a is b for a, b in zip(kept, seen[-1][2][:7], strict=True))  # held, not retaken


def test_glyph_rows_place_each_cell_on_the_pen(headless) -> None:
    app = scenes.text_app()
    app.spawn(Camera2D())
    text = Text("Ab\nc", position=(20, 100), scale=2, color=(1, 0, 0))
    app.spawn(text)
    app.update()
    font = Font.default()
    # cells are 7 x 11 with the pen at (1, 3): a glyph's cell centre is pen + 2 * (2.5, 2.5)
    centres = [g.position.tolist() for g in text.glyphs]
    assert centres == [[25, 105], [37, 105], [49, 105], [25, 85]]  # "\n" gets a glyph too
    rows = pool_rows(app)
    slots = [g.slot for g in text.glyphs]
    assert rows.scale[slots].tolist() == [[14, 22], [14, 22], [0, 0], [14, 22]]
    assert [chr(font.codes[int(f)]) for f in rows.frame[slots]] == ["A", "b", "?", "c"]
    assert rows.color[slots].tolist() == [[1, 0, 0, 1]] * 4
    assert text.lines == 2 and text.size == (2 * 12, 2 * (10 + 7 + 2))  # advances: 6 each


def test_texts_come_and_go_over_frames(headless) -> None:
    app = scenes.text_app()
    app.spawn(Camera2D())
    texts: dict[int, Text] = {}
    rng = np.random.default_rng(3)
    history = []

    def churn(app) -> None:
        for entity in list(texts)[: int(rng.integers(0, 3))]:
            app.despawn(entity)
            del texts[entity]
        for _ in range(int(rng.integers(0, 3))):
            text = Text("x" * int(rng.integers(0, 30)), position=(0, 0))
            texts[app.spawn(text)] = text
        for text in texts.values():
            text.text = "y" * int(rng.integers(0, 30))
        history.append(sum(len(t.text) for t in texts.values()))

    app.add_system(churn, Stage.UPDATE)
    for _ in range(80):
        app.update()
        assert live_glyphs(app) == history[-1]
        if app.resource(Texts).pool(Font.default()).batch is None:
            assert history[-1] == 0  # no glyph in use: no rows, no draw
            continue
        rows = pool_rows(app)
        used = np.zeros(len(rows), bool)
        for text in texts.values():
            used[[g.slot for g in text.glyphs]] = True
        assert not np.any(rows.scale[~used])  # every free glyph draws nothing
        assert sum(len(t.glyphs) for t in texts.values()) == used.sum()  # no slot shared
    assert app.resource(Texts).pool(Font.default()).glyphs  # the pool kept its glyphs


def test_changing_font_moves_the_glyphs_to_its_pool(headless, tmp_path: Path) -> None:
    app = scenes.text_app()
    app.spawn(Camera2D())
    ttf = scenes.test_ttf(tmp_path)
    text = Text("AVo")
    app.spawn(text)
    app.update()
    texts = app.resource(Texts)
    assert len(texts.pool(Font.default())) == 3
    text.font = ttf
    app.update()
    assert len(texts.pool(Font.default())) == 0 and len(texts.pool(ttf)) == 3
    assert all(g._pool.font is ttf for g in text.glyphs)
    assert app.resource(Renderer).draw_calls == 1  # the empty default pool draws no glyph...
    text.font = None
    app.update()
    assert len(texts.pool(ttf)) == 0 and text.font is Font.default()


def test_one_draw_per_atlas_and_text_over_later_sprites(headless, tmp_path: Path) -> None:
    app = scenes.text_app((64, 32))
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    ttf = scenes.test_ttf(tmp_path)
    for i in range(100):  # 1000 and 700 glyphs: below render's 2048 sprites per draw
        app.spawn(Text(f"glyphs {i}", position=(i % 50, i % 30)))
        app.spawn(Text(f"To {i}", ttf, position=(i % 40, i % 20)))
    label = Text("I", position=(10, 10), scale=2)
    app.spawn(label)
    app.update()
    assert app.resource(Renderer).draw_calls == 2
    # a sprite whose batch is made after the text's still draws under it
    app.spawn(Sprite(SpriteSheet(Texture.solid()), position=(32, 16), scale=(64, 32),
                     color=(0, 0, 1, 1)))
    for entity, text in list(esper.get_component(Text)):
        if text is not label:
            app.despawn(entity)
    app.update()
    frame = app.resource(Renderer).read()
    assert np.any(np.all(frame == (255, 255, 255), axis=2))  # the label's white on the blue


def test_glyph_colour_holds_until_the_text_changes(headless) -> None:
    app = scenes.text_app()
    app.spawn(Camera2D())
    text = Text("HIT", color=(1, 1, 1))
    app.spawn(text)
    app.update()
    text.glyphs[1].color = (1, 0, 0)
    app.update()
    assert [g.color.tolist() for g in text.glyphs] == [[1, 1, 1, 1], [1, 0, 0, 1], [1, 1, 1, 1]]
    text.text = "HAT"
    app.update()
    assert text.glyphs[1].color.tolist() == [1, 1, 1, 1]


def test_changing_text_allocates_nothing_per_frame(headless) -> None:
    """Many frames of changing texts: after a warm-up, what a frame allocates is freed in it
    (Python's count of allocated blocks stays put) and no glyph object is made."""
    app = scenes.text_app()
    app.spawn(Camera2D())
    texts = [Text("", position=(0, 10 * i)) for i in range(10)]
    for text in texts:
        app.spawn(text)
    messages = [f"SCORE {n:06d} LEVEL {n % 9}" if n % 3 else f"HI {n}" for n in range(64)]

    def change(app) -> None:
        for i, text in enumerate(texts):
            text.text = messages[(app.time.frame + 7 * i) % len(messages)]

    app.add_system(change, Stage.RENDER)
    for _ in range(60):  # warm up: the pool grows to its most text, caches fill
        app.update()
    pool = app.resource(Texts).pool(Font.default())
    glyphs = list(pool.glyphs)
    counts = []
    for _ in range(3):  # the first window fills numpy's and Python's small bounded caches
        for _ in range(200):  # 2000 text changes
            app.update()
        gc.collect()
        counts.append(sys.getallocatedblocks())
    # a leak of one object per text change would be 2000 blocks a window
    assert counts[2] - counts[1] < 100, f"allocated blocks after each 200 frames: {counts}"
    assert all(a is b for a, b in zip(pool.glyphs, glyphs, strict=True))
    assert len(pool.glyphs) == len(glyphs)


def test_bad_values_are_refused_by_field(headless) -> None:
    cases = [
        (dict(text=5), TypeError, "Text.text = 5: expected a str"),
        (dict(font="mono"), TypeError, "Text.font = 'mono': expected a Font"),
        (dict(position=(1, float("nan"))), ValueError, "Text.position .* 2 finite numbers"),
        (dict(align="middle"), ValueError, "Text.align = 'middle': expected one of left"),
        (dict(anchor="centre"), ValueError, "Text.anchor = 'centre': expected one of"),
        (dict(scale=0), ValueError, r"Text.scale = 0: expected a finite number in \(0, 1e\+06\]"),
        (dict(width=-5), ValueError, "Text.width = -5"),
        (dict(color=(1, 1)), ValueError, "Text.color .* 3 or 4 finite numbers"),
    ]
    for options, error, message in cases:
        with pytest.raises(error, match=message):
            Text(**options)
    text = Text("ok")
    with pytest.raises(ValueError, match=r"Text\.line_spacing = inf"):
        text.line_spacing = float("inf")
    assert text.line_spacing == 1.0


def test_one_text_on_two_entities_is_refused(headless) -> None:
    app = scenes.text_app()
    text = Text("twice")
    app.spawn(text)
    app.spawn(text)
    with pytest.raises(ValueError, match="this Text is already the component of entity"):
        app.update()


def test_texts_need_their_app_world(headless) -> None:
    app = scenes.text_app()
    app.update()
    assert isinstance(app.resource(Texts).sprites, Sprites)
    with pytest.raises(Exception, match="Texts"):
        app.resource(Texts).update()  # outside app.use_world()


def test_a_text_parented_to_a_moving_thing_follows_it(headless) -> None:
    from sinewy.render.transform import Transform, Transforms

    app = scenes.text_app()
    app.spawn(Camera2D())
    app.build()
    app.resource(Transforms).interpolate = False
    ship = Transform(position=(50, 40, 0))
    label = Transform(position=(0, 12, 0))
    ship.add_child(label)
    app.spawn(ship)
    moving = Text("HP 3", position=(999, 999), snap=False)  # its own position is not used
    entity = app.spawn(label, moving)
    still = Text("HP 3", position=(0, 0), snap=False)  # the same text laid out at the origin
    app.spawn(still)
    seen = []

    def fly(app) -> None:
        ship.position = (50 + 3 * app.time.step, 40 + 0.5 * app.time.step, 0)

    def look(app) -> None:
        place = ship.position[:2] + np.array([0, 12])
        seen.append((place, np.array([g.position for g in moving.glyphs]),
                     np.array([g.position for g in still.glyphs])))

    app.add_system(fly, Stage.UPDATE)
    app.add_system(look, Stage.COLLISION)  # after the step, before the next layout
    app.run(frames=10)
    for place, glyphs, origin in seen[1:]:  # the layout of the frame before: one step behind
        assert np.allclose(glyphs, origin + place - (3, 0.5), atol=1e-4)
    app = scenes.text_app()
    app.spawn(Camera2D())
    label = Transform(position=(30, 20, 0))
    text = Text("A", position=(5, 5), snap=False)
    entity = app.spawn(label, text)
    app.update()
    at_transform = text.glyphs[0].position
    with app.use_world():
        esper.remove_component(entity, Transform)
    app.update()
    assert np.allclose(text.glyphs[0].position - at_transform, (-25, -15))  # its own place again
