"""The examples run through the `sinewy` command as a user would run them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
SINEWY = Path(sys.executable).with_name("sinewy")


def run(*args: str) -> str:
    done = subprocess.run([str(SINEWY), "run", *args], capture_output=True, text=True,
                          timeout=240, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_hello_ecs_reports_what_it_did() -> None:
    out = run("examples/hello_ecs.py", "--headless", "--frames", "60")
    assert "1000 entities in a table" in out
    assert "60 frames, 60 fixed steps" in out


def test_orbit_records_a_moving_gif(tmp_path: Path) -> None:
    gif = tmp_path / "orbit.gif"
    out = run("examples/orbit.py", "--headless", "--frames", "30", "--size", "160x120",
              "--record", str(gif))
    assert "orbit: 30 frames" in out
    with Image.open(gif) as image:
        assert image.size == (160, 120)
        frames = []
        for index in (0, image.n_frames - 1):
            image.seek(index)
            frames.append(np.asarray(image.convert("RGB"), np.int16))
    assert np.abs(frames[0] - frames[1]).mean() > 0.5  # the cube turned, the lights pulsed


def test_orbit_steered_by_scripted_input(tmp_path: Path) -> None:
    script = tmp_path / "reverse.jsonl"
    lines = [{"format": "sinewy-input", "version": 1},
             {"frame": 5, "press": "space"}, {"frame": 6, "release": "space"}]
    script.write_text("".join(json.dumps(line) + "\n" for line in lines))
    out = run("examples/orbit.py", "--headless", "--frames", "20", "--size", "64x48",
              "--input-script", str(script))
    assert "speed -1.20 rad/s" in out


def test_orbit_hud_bar_stays_on_a_smaller_frame(tmp_path: Path) -> None:
    still = tmp_path / "orbit.png"
    run("examples/orbit.py", "--headless", "--frames", "3", "--size", "200x150",
        "--record", str(still))
    frame = np.asarray(Image.open(still).convert("RGB"), np.int16)[::-1]  # rows bottom-up
    # the speed bar (1.2 rad/s: 48 px wide, 10 high) ends 24 px from the right edge, at y 24
    bar, ground = frame[20:29, 130:175], frame[40:50, 130:175]
    assert bar.mean() > ground.mean() + 50, (bar.mean(), ground.mean())


def test_colliding_spheres_shows_text_over_highlighted_contacts(tmp_path: Path) -> None:
    """The recorded frame has the HUD text over the 3D scene, and red and blue balls."""
    still = tmp_path / "spheres.png"
    run("examples/colliding_spheres.py", "--headless", "--frames", "90", "--size", "320x240",
        "--record", str(still))
    frame = np.asarray(Image.open(still).convert("RGB"), np.int16)
    text = frame[4:40, 4:200]
    assert (text.min(axis=2) > 200).sum() > 200  # white pixel-font strokes at the top left
    red = (frame[..., 0] > 150) & (frame[..., 1] < 90) & (frame[..., 2] < 90)
    blue = (frame[..., 2] > 150) & (frame[..., 0] < 120)
    assert red.sum() > 100 and blue.sum() > 100, (red.sum(), blue.sum())


def test_colliding_spheres_red_exactly_while_touching() -> None:
    """Over many frames the red balls are the ones within two radii of another, measured here
    from their transforms (not through the collision plugin)."""
    import importlib.util

    from sinewy.collision import CollisionPlugin
    from sinewy.core.app import App, Stage
    from sinewy.fonts import FontsPlugin
    from sinewy.render import RenderPlugin

    spec = importlib.util.spec_from_file_location("spheres", ROOT / "examples/colliding_spheres.py")
    scene = importlib.util.module_from_spec(spec)
    sys.modules["spheres"] = scene  # dataclasses look their module up
    spec.loader.exec_module(scene)
    app = App([RenderPlugin(160, 120, headless=True), CollisionPlugin(), FontsPlugin()],
              headless=True)
    scene.setup(app)
    seen = {"touching": 0, "frames": 0}

    def check(app: App) -> None:
        balls = app.resource(scene.Balls)
        centres = np.array([b.transform.position for b in balls.objects], np.float64)
        radius = 0.5 * 0.9
        gaps = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
        np.fill_diagonal(gaps, np.inf)
        near = gaps.min(axis=1)
        for ball, gap in zip(balls.objects, near, strict=True):
            red = ball.graphics.material is scene.TOUCHING
            if abs(gap - 2 * radius) > 1e-4:  # not on the edge of touching
                assert red == (gap < 2 * radius), (app.time.frame, gap)
        seen["touching"] += sum(b.graphics.material is scene.TOUCHING for b in balls.objects)
        seen["frames"] += 1

    app.add_system(check, Stage.RENDER)
    app.run(frames=150)
    assert seen["frames"] == 150 and seen["touching"] > 20
