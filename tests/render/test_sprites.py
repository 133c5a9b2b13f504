"""Sprites: one instanced draw per texture and shader, per-sprite values on screen, sheets from
files, interpolation, deletion."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import render_scenes as scenes
from PIL import Image
from sinewy.core.app import App, Order, Stage
from sinewy.core.clock import FixedClock
from sinewy.render.camera import Camera2D
from sinewy.render.capture import Recorder
from sinewy.render.material import Texture
from sinewy.render.plugin import RenderPlugin
from sinewy.render.sprites import DRAW_CHUNK, Sprite, Sprites, SpriteSheet, _wrap
from sinewy.render.system import Renderer

pytestmark = pytest.mark.gl


def _run(app: App, frames: int = 1) -> np.ndarray:
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=frames)
    return recorder.frames[-1]


def _pixel(frame: np.ndarray, x: float, y: float) -> tuple[int, ...]:
    """The pixel at (x, y) in GL coordinates (origin bottom-left)."""
    return tuple(int(c) for c in frame[frame.shape[0] - 1 - int(y), int(x)])


def test_thousands_of_sprites_take_one_draw_per_texture() -> None:
    app = App(plugins=[RenderPlugin(200, 100)], headless=True)
    app.spawn(Camera2D())
    sheets = [SpriteSheet(Texture.solid((255, 0, 0, 255))), SpriteSheet(Texture.solid())]
    rng = np.random.default_rng(0)
    for i in range(3000):
        app.spawn(Sprite(sheets[i % 2], position=rng.uniform(0, 100, 2), scale=2))
    calls = []
    app.add_system(lambda app: calls.append(app.resource(Renderer).draw_calls), Stage.SHUTDOWN)
    _run(app)
    assert calls == [2]
    assert len(app.resource(Sprites)) == 3000


def test_a_batch_larger_than_a_draw_chunk_draws_every_sprite_once() -> None:
    # one 1-pixel sprite per pixel centre: a wrong chunk offset moves, doubles or drops sprites
    width, height, count = 80, 60, 2 * DRAW_CHUNK + 100
    app = App(plugins=[RenderPlugin(width, height)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    sheet = SpriteSheet(Texture.solid())
    rng = np.random.default_rng(3)
    cells = rng.permutation(width * height)[:count]
    for cell in cells:
        app.spawn(Sprite(sheet, position=(cell % width + 0.5, cell // width + 0.5), scale=1,
                         color=(1, 1, 1, 0.5)))  # half alpha: a sprite drawn twice is brighter
    calls = []
    app.add_system(lambda app: calls.append(app.resource(Renderer).draw_calls), Stage.SHUTDOWN)
    frame = _run(app)
    assert calls == [-(-count // DRAW_CHUNK)]
    lit = np.zeros((height, width), bool)
    lit[cells // width, cells % width] = True
    red = frame[::-1, :, 0].astype(int)  # rows bottom-up, as GL counts them
    assert np.all(np.abs(red[lit] - 128) <= 1) and np.all(red[~lit] == 0)


def test_frame_indices_wrap_like_np_mod() -> None:
    rng = np.random.default_rng(4)
    values = np.concatenate([np.arange(-300, 300), rng.integers(-2**24, 2**24, 20_000)])
    for count in (1, 3, 8, 12, 255):
        counts = np.full(values.shape, count, np.float32)
        wrapped = _wrap(values.astype(np.float32), counts)
        assert np.array_equal(wrapped, np.mod(values.astype(np.float32), counts))


def test_position_scale_colour_frame_and_rotation_on_screen() -> None:
    app = App(plugins=[RenderPlugin(200, 100)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))  # one unit per pixel, origin bottom-left
    sheet = SpriteSheet(Texture(scenes.sheet_pixels(8), filter="nearest"), 4, 2)
    app.spawn(Sprite(sheet, position=(20, 20), scale=16, frame=1))  # green disc
    app.spawn(Sprite(sheet, position=(60, 20), scale=16, frame=6, color=(1, 1, 1, 1)))  # orange
    app.spawn(Sprite(sheet, position=(100, 20), scale=16, frame=7, color=(0, 0, 1, 1)))  # tinted
    app.spawn(Sprite(sheet, position=(140, 20), scale=16, frame=8 + 2))  # wraps to frame 2: blue
    bar = SpriteSheet(Texture.solid())
    app.spawn(Sprite(bar, position=(100, 70), scale=(60, 4), rotation=np.pi / 2))  # now upright
    frame = _run(app)
    assert _pixel(frame, 20, 20) == (64, 255, 64)
    assert _pixel(frame, 60, 20) == (255, 160, 32)
    assert _pixel(frame, 100, 20) == (0, 0, 255)
    assert _pixel(frame, 140, 20) == (64, 64, 255)
    assert _pixel(frame, 12.5, 12.5) == (0, 0, 0)  # the disc's transparent corner
    assert _pixel(frame, 100, 95) == (255, 255, 255)  # rotated: tall, not wide
    assert _pixel(frame, 125, 70) == (0, 0, 0)


def test_alpha_blending() -> None:
    app = App(plugins=[RenderPlugin(40, 40)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 1, 1)))
    app.spawn(Sprite(SpriteSheet(Texture.solid()), position=(20, 20), scale=20,
                     color=(1, 0, 0, 0.5)))
    red, green, blue = _pixel(_run(app), 20, 20)
    assert abs(red - 128) <= 1 and green == 0 and abs(blue - 127) <= 1


def test_sheet_from_png_file(tmp_path: Path) -> None:
    Image.fromarray(scenes.sheet_pixels(8)).save(tmp_path / "sheet.png")
    sheet = SpriteSheet.from_file(tmp_path / "sheet.png", columns=4, rows=2)
    assert sheet.frame_count == 8 and sheet.frame_size == (8, 8)
    with pytest.raises(ValueError, match="do not divide"):
        SpriteSheet.from_file(tmp_path / "sheet.png", columns=3, rows=2)


def test_moving_sprites_interpolate_and_deleted_sprites_vanish() -> None:
    app = App(plugins=[RenderPlugin(100, 20)], headless=True)
    app.spawn(Camera2D())
    sheet = SpriteSheet(Texture.solid())
    mover = Sprite(sheet, position=(10, 10), scale=4)
    app.spawn(mover)
    doomed = app.spawn(Sprite(sheet, position=(90, 10), scale=4))

    def move(app: App) -> None:
        batch = app.resource(Sprites).batch(sheet)
        batch.table.position[:, 0] += 10  # vectorised update of the batch columns

    app.add_system(move, Stage.UPDATE)
    app.add_system(lambda app: app.despawn(doomed) if app.time.frame == 1 else None,
                   Stage.ANIMATION)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=3)
    # headless: one step per frame, alpha 0, so frame n draws the state before step n
    xs = [int(np.flatnonzero(f[10, :60, 0] > 0).mean().round()) for f in recorder.frames]
    assert xs == [10, 20, 30]
    assert recorder.frames[0][10, 90, 0] == 255 and recorder.frames[1][10, 90, 0] == 0
    assert mover.position.tolist() == [40.0, 10.0]


def test_setting_a_bound_sprite_changes_what_is_drawn() -> None:
    app = App(plugins=[RenderPlugin(40, 40)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    sheet = SpriteSheet(Texture(scenes.sheet_pixels(8), filter="nearest"), 4, 2)
    sprite = Sprite(sheet, position=(20, 20), scale=16, frame=0)
    app.spawn(sprite)

    def change(app: App) -> None:
        if app.time.frame == 1:
            sprite.frame = 2
            sprite.color = (1, 1, 1, 1)
            sprite.position = (10, 10)

    app.add_system(change, Stage.ANIMATION)  # after the step: drawn from the current values
    recorder = Recorder()
    app.insert_resource(recorder)
    app.build()
    app.resource(Sprites).interpolate = False
    app.run(frames=2)
    frames = recorder.frames
    assert _pixel(frames[0], 20, 20) == (255, 64, 64)  # frame 0: red
    assert _pixel(frames[1], 10, 10) == (64, 64, 255)  # frame 2: blue, moved
    assert _pixel(frames[1], 24, 24) == (0, 0, 0)


def test_sheets_cut_from_one_texture_share_a_draw_call() -> None:
    texture = Texture(scenes.sheet_pixels(8), filter="nearest")
    by_four, by_two = SpriteSheet(texture, 4, 2), SpriteSheet(texture, 2, 1)
    app = App(plugins=[RenderPlugin(60, 20)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    app.spawn(Sprite(by_four, position=(10, 10), scale=16, frame=5))  # cyan disc
    app.spawn(Sprite(by_two, position=(40, 10), scale=(32, 16), frame=1))  # right half
    recorder = Recorder()
    app.insert_resource(recorder)
    calls = []
    app.add_system(lambda app: calls.append(app.resource(Renderer).draw_calls), Stage.SHUTDOWN)
    app.run(frames=1)
    frame = recorder.frames[0]
    assert calls == [1]
    assert _pixel(frame, 10, 10) == (64, 255, 255)
    # by_two's frame 1 is the texture's right half: blue, yellow over orange, white
    assert _pixel(frame, 32, 14) == (64, 64, 255) and _pixel(frame, 48, 14) == (255, 255, 64)
    assert _pixel(frame, 32, 6) == (255, 160, 32) and _pixel(frame, 48, 6) == (255, 255, 255)


def test_frames_between_steps_draw_interpolated_positions() -> None:
    # 1.5 fixed steps of clock per frame: steps per frame go 1, 2, 1 and alpha 0.5, 0, 0.5
    app = App(plugins=[RenderPlugin(100, 10)], headless=True, clock=FixedClock(1.5 / 60))
    app.spawn(Camera2D())
    sheet = SpriteSheet(Texture.solid())
    app.spawn(Sprite(sheet, position=(10, 5), scale=2))

    def move(app: App) -> None:
        app.resource(Sprites).batch(sheet).table.position[:, 0] += 10

    app.add_system(move, Stage.UPDATE)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=3)
    xs = [float(np.flatnonzero(f[5, :, 0] > 0).mean()) for f in recorder.frames]
    assert np.allclose(xs, [15, 30, 45], atol=0.6)  # evenly spaced: 1.5 steps per frame


def test_changing_a_bound_sprites_sheet_draws_the_new_sheet() -> None:
    app = App(plugins=[RenderPlugin(40, 40)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    cut = SpriteSheet(Texture(scenes.sheet_pixels(8), filter="nearest"), 4, 2)
    plain = SpriteSheet(Texture.solid((0, 255, 0, 255)))
    sprite = Sprite(cut, position=(20, 20), scale=16, frame=2)
    other = Sprite(cut, position=(5, 5), scale=4, frame=0)
    app.spawn(sprite)
    app.spawn(other)

    def change(app: App) -> None:
        if app.time.frame == 1:
            sprite.sheet = plain
        if app.time.frame == 2:
            sprite.sheet = SpriteSheet(cut.texture, 2, 1)  # same texture, another grid
            sprite.frame = 1

    app.add_system(change, Stage.ANIMATION)
    recorder = Recorder()
    app.insert_resource(recorder)
    app.run(frames=3)
    frames = recorder.frames
    assert _pixel(frames[0], 20, 20) == (64, 64, 255)  # frame 2 of the 4x2 cut: blue
    assert _pixel(frames[1], 20, 20) == (0, 255, 0)  # the plain sheet
    assert _pixel(frames[2], 14, 22) == (64, 64, 255)  # right half of the 2x1 cut
    assert _pixel(frames[2], 26, 22) == (255, 255, 64)
    assert sprite.position.tolist() == [20.0, 20.0] and sprite.frame == 1
    assert _pixel(frames[2], 5, 5) == (255, 64, 64)  # the other sprite kept its place
    assert len(app.resource(Sprites).batch(plain)) == 0


def test_bad_sprite_values_are_named() -> None:
    sprite = Sprite(SpriteSheet(Texture.solid()))
    sprite.color = (1, 0, 0)  # RGB, as the constructor takes
    assert sprite.color.tolist() == [1, 0, 0, 1]
    with pytest.raises(ValueError, match=r"Sprite.color = .*expected 3 or 4"):
        sprite.color = (1, 0)
    with pytest.raises(TypeError, match=r"Sprite\.sheet = .*expected a SpriteSheet"):
        sprite.sheet = Texture.solid()
    with pytest.raises(ValueError, match=r"Sprite.rotation = nan: expected a finite number"):
        sprite.rotation = float("nan")
    with pytest.raises(ValueError, match=r"Sprite.frame = 'walk': expected a finite number"):
        sprite.frame = "walk"
    with pytest.raises(ValueError, match=r"Sprite.frame = inf: expected a finite number"):
        Sprite(SpriteSheet(Texture.solid()), frame=float("inf"))
    sprite.frame = 2.75  # animation time times frame rate: the frame it is in
    assert sprite.frame == 2


def test_sprites_added_every_frame_grow_the_storage_buffer_geometrically() -> None:
    app = App(plugins=[RenderPlugin(32, 32)], headless=True)
    app.spawn(Camera2D())
    sheet = SpriteSheet(Texture.solid())
    buffers: dict[int, object] = {}  # keeps each buffer object, so no id is reused

    def add(app: App) -> None:
        for i in range(100):
            app.spawn(Sprite(sheet, position=(i % 32, i // 32), scale=1))

    def watch(app: App) -> None:
        sprites = app.resource(Sprites)
        storage = next(iter(sprites._gpu.values())).storage
        buffers[id(storage)] = storage

    app.add_system(add, Stage.UPDATE)
    app.build()  # added after the render plugin's draw, at the same label: runs after it
    app.add_system(watch, Stage.RENDER, order=Order.LAST)
    app.run(frames=60)  # 6000 sprites, 100 more each frame
    assert len(app.resource(Sprites)) == 6000
    assert len(buffers) <= 5  # 1024 doubled to 8192: not one new buffer per frame


def test_rotation_interpolates_the_short_way_round() -> None:
    # a game keeping its angle in [0, 2 pi): 6.2 -> 0.05 rad is a small turn, not half a turn
    pixels = np.zeros((1, 2, 4), np.uint8)
    pixels[0, 0], pixels[0, 1] = (255, 0, 0, 255), (0, 255, 0, 255)  # red left, green right
    sheet = SpriteSheet(Texture(pixels, filter="nearest"))
    app = App(plugins=[RenderPlugin(40, 20)], headless=True, clock=FixedClock(1.5 / 60))
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    sprite = Sprite(sheet, position=(20, 10), scale=(20, 4), rotation=6.2)
    app.spawn(sprite)

    def turn(app: App) -> None:
        sprite.rotation = 0.05

    app.add_system(turn, Stage.UPDATE)
    frame = _run(app)  # frame 0: one step, drawn half way (alpha 0.5) from 6.2 to 0.05
    assert _pixel(frame, 13, 10) == (255, 0, 0) and _pixel(frame, 27, 10) == (0, 255, 0)


def test_a_texture_no_sprite_uses_any_more_is_dropped_with_its_batch() -> None:
    # a score drawn into a new texture whenever it changes: the old batches must not pile up
    app = App(plugins=[RenderPlugin(20, 20)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    textures: list[Texture] = []
    shown: list[int] = []
    seen: list[tuple[int, int]] = []

    def rewrite(app: App) -> None:
        if shown:
            app.despawn(shown.pop())
        textures.append(Texture.solid((len(textures) % 256, 255, 0, 255)))
        shown.append(app.spawn(Sprite(SpriteSheet(textures[-1]), position=(10, 10), scale=8)))

    def watch(app: App) -> None:
        sprites = app.resource(Sprites)
        seen.append((len(sprites.batches), sum(bool(t._gpu) for t in textures)))

    app.add_system(rewrite, Stage.UPDATE)
    app.build()  # added after the render plugin's draw, at the same label: runs after it
    app.add_system(watch, Stage.RENDER, order=Order.LAST)
    frame = _run(app, frames=30)
    assert max(seen) == (1, 1)
    assert _pixel(frame, 10, 10) == (29, 255, 0)  # the newest texture


def test_a_sprite_on_a_child_transform_is_drawn_where_its_transform_is() -> None:
    from sinewy.render.transform import Transform, Transforms

    app = App(plugins=[RenderPlugin(120, 120)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    app.build()
    app.resource(Transforms).interpolate = False  # each frame draws the current step
    parent = Transform(position=(60, 60, 0))
    child = Transform(position=(30, 0, 5))  # z does not move a 2D sprite
    parent.add_child(child)
    app.spawn(parent)
    sprite = Sprite(SpriteSheet(Texture.solid()), position=(5, 5), scale=4)
    app.spawn(child, sprite)
    frames: list[tuple[float, np.ndarray]] = []
    recorder = Recorder()
    app.insert_resource(recorder)

    def turn(app: App) -> None:
        angle = 0.3 * app.time.step
        parent.rotation = (0, 0, np.sin(angle / 2), np.cos(angle / 2))
        parent.position = (60 + app.time.step, 60, 0)
        frames.append((angle, np.array([60 + app.time.step, 60.0])))

    app.add_system(turn, Stage.UPDATE)
    app.run(frames=12)
    for (angle, centre), frame in zip(frames, recorder.frames, strict=True):
        expected = centre + 30 * np.array([np.cos(angle), np.sin(angle)])  # plain trigonometry
        lit = np.argwhere(frame[::-1, :, 0] > 128)
        assert len(lit), f"angle {angle}: the sprite is not on screen"
        assert np.allclose(lit.mean(axis=0)[::-1] + 0.5, expected, atol=0.6)
    last_angle, last_centre = frames[-1]
    assert np.allclose(sprite.position, last_centre + 30 * np.array(
        [np.cos(last_angle), np.sin(last_angle)]), atol=1e-3)
    assert sprite.rotation == pytest.approx(np.arctan2(np.sin(last_angle), np.cos(last_angle)),
                                            abs=1e-5)


def test_snap_rounds_the_place_a_transform_gives_half_to_even() -> None:
    from sinewy.render.transform import Transform

    app = App(plugins=[RenderPlugin(64, 64)], headless=True)
    app.spawn(Camera2D())
    app.build()
    app.resource(Sprites).snap = True
    places = [(10.5, 20.5), (11.5, 3.25), (-2.5, 7.75)]
    sprites = [Sprite(SpriteSheet(Texture.solid()), scale=1) for _ in places]
    for (x, y), sprite in zip(places, sprites, strict=True):
        app.spawn(Transform((x, y, 0)), sprite)
    app.run(frames=2)
    expected = [(10, 20), (12, 3), (-2, 8)]  # Python's round: half to even, as np.round
    assert [tuple(s.position) for s in sprites] == [tuple(map(float, e)) for e in expected]
    assert expected == [(round(x), round(y)) for x, y in places]
