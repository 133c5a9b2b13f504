"""Fonts benchmark: change texts totalling 10k glyphs and draw them in one frame, with pooled
glyphs (sinewy.fonts) against re-creating the glyph objects (one render Sprite per character,
spawned anew at each change, the way a bitmap font is done by hand without the package).
Headless EGL (llvmpipe here). The measure is the process CPU time of a frame until glFinish
returns (every thread, llvmpipe's included; best of rounds): on a shared machine wall time
also counts the time spent waiting for a core, so it is given in the params only.

    .venv/bin/python bench/bench_fonts.py
"""

from __future__ import annotations

from collections.abc import Callable

import esper
import numpy as np
from _common import Timing, best_time, record
from bench_render import finisher
from sinewy.core.app import App, Order, Stage
from sinewy.fonts import Font, FontsPlugin, Text, Texts
from sinewy.render import Camera2D, Renderer, RenderPlugin, Sprite

WIDTH, HEIGHT = 640, 480
TEXTS, LENGTH = 200, 50  # 10 000 glyphs in all
WORDS = ["SCORE", "hits", "LEVEL", "bonus", "x2", "READY", "combo", "lives", "Time:", "99"]


def messages(count: int, seed: int = 5) -> list[str]:
    """Messages of 45 to 55 characters (averaging LENGTH), words and numbers."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        length = LENGTH + int(rng.integers(-5, 6))
        words = " ".join(rng.choice(WORDS, 20)) + f" {int(rng.integers(1e9))}"
        out.append(words[:length].ljust(length, "."))
    return out


def text_app(plugins: list) -> App:
    app = App(plugins=[RenderPlugin(WIDTH, HEIGHT, headless=True), *plugins], headless=True)
    app.spawn(Camera2D(clear_color=(0.1, 0.1, 0.1, 1)))
    return app


def pooled() -> App:
    """Texts whose ``.text`` changes every frame (the glyphs come from the pool)."""
    app = text_app([FontsPlugin()])
    texts = [Text("", position=(4, HEIGHT - 2 - 12 * (i % 40)), anchor="top")
             for i in range(TEXTS)]
    for text in texts:
        app.spawn(text)
    pool = messages(4 * TEXTS)

    def change(app: App) -> None:
        start = app.time.frame % (3 * TEXTS)
        for text, message in zip(texts, pool[start:start + TEXTS], strict=True):
            text.text = message

    app.add_system(change, Stage.RENDER)
    return app


def recreated() -> App:
    """The baseline: each change despawns the text's glyph sprites and spawns new ones, laid out
    character by character with the same font's advances."""
    app = text_app([])
    font = Font.default()
    sheet, (cell_w, cell_h), (ox, oy) = font.sheet, font.cell, font.origin
    glyphs: list[list[int]] = [[] for _ in range(TEXTS)]
    pool = messages(4 * TEXTS)

    def change(app: App) -> None:
        start = app.time.frame % (3 * TEXTS)
        for i, message in enumerate(pool[start:start + TEXTS]):
            for entity in glyphs[i]:
                esper.delete_entity(entity)
            x, y = 4.0, HEIGHT - 2 - 12 * (i % 40) - font.ascent
            sprites = []
            for char in message:
                index = int(font.index(np.array([ord(char)], np.uint32))[0])
                sprites.append(app.spawn(Sprite(
                    sheet, position=(x - ox + cell_w / 2, y - oy + cell_h / 2), frame=index)))
                x += float(font.advance[index])
            glyphs[i] = sprites

    app.add_system(change, Stage.INPUT, order=Order.EARLY)  # before render's INPUT sync binds them
    return app


def cpu_time(frame: Callable[[], None], finish: Callable[[], None], frames: int,
             repeat: int) -> Timing:
    """CPU seconds per frame (``frame`` then ``finish``), best of ``repeat`` rounds."""
    return best_time(lambda: (frame(), finish()), repeat=repeat, number=frames, setup=finish)


def bench_update() -> None:
    app = pooled()
    app.update()  # start up, grow the pool
    renderer = app.resource(Renderer)
    finish = finisher(renderer)
    ours = cpu_time(app.update, finish, frames=10, repeat=7)
    glyphs = sum(len(t.text) for _, t in app_texts(app))
    calls = renderer.draw_calls
    texts = [t for _, t in app_texts(app)]

    def lay_out_only() -> None:  # the text system alone: every text changed, laid out
        for text in texts:
            text.text = text.text[1:] + text.text[0]
        with app.use_world():
            app.resource(Texts).update()

    layout = cpu_time(lay_out_only, lambda: None, frames=10, repeat=7)
    app.shutdown()
    base = recreated()
    base.update()
    baseline = cpu_time(base.update, finisher(base.resource(Renderer)), frames=3,
                                       repeat=3)
    base.shutdown()
    record("fonts.update.10k", ours * 1e3, "ms/frame (CPU)", "re-creating the glyph objects",
           baseline * 1e3,
           {"texts": TEXTS, "glyphs": glyphs, "size": f"{WIDTH}x{HEIGHT}", "draw_calls": calls,
            "text_system_cpu_ms": round(layout * 1e3, 2), "renderer": "llvmpipe (EGL)",
            "measures": "process CPU time of a whole frame until GL finished, best of rounds",
            "baseline_is": "one render Sprite per character, despawned and spawned anew at "
                           "each change"})


def app_texts(app: App) -> list[tuple[int, Text]]:
    with app.use_world():
        return list(esper.get_component(Text))


if __name__ == "__main__":
    bench_update()
