"""Fonts benchmark: change texts totalling 10k glyphs and draw them in one frame, with pooled
glyphs (sinewy.fonts) against a sprite pool written by hand (one render Sprite per character
slot, spawned once, frames and positions set at each change: a bitmap font done by hand
without the package), and (``fonts.update.10k.arcade``) against ``arcade.Text`` where arcade
can be installed for the bench.
Headless EGL (llvmpipe here). The measure is the process CPU time of a frame until glFinish
returns (every thread, llvmpipe's included; best of rounds): on a shared machine wall time
also counts the time spent waiting for a core, so it is given in the params only.

    .venv/bin/python bench/bench_fonts.py
"""

from __future__ import annotations

from collections.abc import Callable

import esper
import numpy as np
from _common import ROOT, Timing, best_time, record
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


def hand_pooled() -> App:
    """The baseline: a bitmap font done by hand with a sprite pool, as a user writes it without
    the package: each text owns one render Sprite per character slot, spawned once; a change
    sets each slot's frame and position from the same font's indices and advances, and shrinks
    the unused slots to nothing."""
    app = text_app([])
    font = Font.default()
    sheet, (cell_w, cell_h), (ox, oy) = font.sheet, font.cell, font.origin
    pool = messages(4 * TEXTS)
    slots = LENGTH + 5  # the longest message
    glyphs = [[Sprite(sheet, scale=(0, 0)) for _ in range(slots)] for _ in range(TEXTS)]
    for sprites in glyphs:
        for sprite in sprites:
            app.spawn(sprite)

    def change(app: App) -> None:
        start = app.time.frame % (3 * TEXTS)
        for i, message in enumerate(pool[start:start + TEXTS]):
            x, y = 4.0, HEIGHT - 2 - 12 * (i % 40) - font.ascent
            indices = font.index(np.fromiter(map(ord, message), np.uint32, len(message)))
            sprites = glyphs[i]
            for sprite, index in zip(sprites, indices.tolist(), strict=False):
                sprite.frame = index
                sprite.position = (x - ox + cell_w / 2, y - oy + cell_h / 2)
                sprite.scale = (cell_w, cell_h)
                x += float(font.advance[index])
            for sprite in sprites[len(message):]:
                sprite.scale = (0, 0)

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
    base = hand_pooled()
    base.update()
    baseline = cpu_time(base.update, finisher(base.resource(Renderer)), frames=10, repeat=7)
    base.shutdown()
    record("fonts.update.10k", ours * 1e3, "ms/frame (CPU)", "a sprite pool written by hand",
           baseline * 1e3,
           {"texts": TEXTS, "glyphs": glyphs, "size": f"{WIDTH}x{HEIGHT}", "draw_calls": calls,
            "text_system_cpu_ms": round(layout * 1e3, 2), "renderer": "llvmpipe (EGL)",
            "measures": "process CPU time of a whole frame until GL finished, best of rounds",
            "baseline_is": "one render Sprite per character slot, spawned once; each change "
                           "sets the slots' frames and positions"})
    bench_arcade()


ARCADE = ROOT / "build" / "bench" / "arcade"  # make bench installs arcade here when it can
ARCADE_CHILD = """
import json, os, sys, time
os.environ["ARCADE_HEADLESS"] = "1"
import arcade
texts_n, height, frames, rounds = (int(a) for a in sys.argv[1:5])
messages = json.loads(sys.stdin.read())
window = arcade.Window(640, 480, visible=False)
texts = [arcade.Text("", 4, height - 2 - 12 * (i % 40), font_size=8, anchor_y="top")
         for i in range(texts_n)]

def frame(k):
    window.clear()
    start = k % (3 * texts_n)
    for text, message in zip(texts, messages[start:start + texts_n]):
        text.text = message
        text.draw()
    window.ctx.finish()

frame(0)
best, k = float("inf"), 1
for _ in range(rounds):
    cpu = time.process_time()
    for _ in range(frames):
        frame(k)
        k += 1
    best = min(best, (time.process_time() - cpu) / frames)
print(json.dumps({"cpu_s": best, "version": arcade.version.VERSION}))
"""


def bench_arcade() -> None:
    """``fonts.update.10k.arcade``: the same changes drawn with ``arcade.Text`` (arcade 3,
    headless EGL), where ``make bench`` could install arcade (under build/bench/arcade). arcade
    runs in a child process of its own (its dependencies beside this venv's), which reports its
    CPU time per frame; sinewy's side is measured here with the same frames and rounds."""
    import json
    import os
    import subprocess
    import sys

    if not (ARCADE / "arcade").is_dir():
        print(f"skipped fonts.update.10k.arcade: arcade is not installed under {ARCADE}")
        return
    env = {**os.environ, "PYTHONPATH": str(ARCADE)}
    done = subprocess.run([sys.executable, "-c", ARCADE_CHILD, str(TEXTS), str(HEIGHT), "10",
                           "7"], input=json.dumps(messages(4 * TEXTS)), capture_output=True,
                          text=True, env=env, timeout=600, check=False)
    if done.returncode:
        print(f"skipped fonts.update.10k.arcade: {done.stderr.strip().splitlines()[-1:]}")
        return
    theirs = json.loads(done.stdout.splitlines()[-1])
    app = pooled()
    app.update()
    ours = cpu_time(app.update, finisher(app.resource(Renderer)), frames=10, repeat=7)
    app.shutdown()
    record("fonts.update.10k.arcade", ours * 1e3, "ms/frame (CPU)",
           f"arcade.Text (arcade {theirs['version']}), set and drawn", theirs["cpu_s"] * 1e3,
           {"texts": TEXTS, "size": f"{WIDTH}x{HEIGHT}", "renderer": "llvmpipe (EGL)",
            "baseline_process": "a child process (arcade's dependencies), CPU time per frame, "
                                "best of 7 rounds of 10 frames, as sinewy's"})


def app_texts(app: App) -> list[tuple[int, Text]]:
    with app.use_world():
        return list(esper.get_component(Text))


if __name__ == "__main__":
    bench_update()
