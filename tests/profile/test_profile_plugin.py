"""The profile plugin: off by default; ``--profile`` prints every stage and system of the run
with draw calls; F3 shows the live overlay over the game, and F3 again hides it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from sinewy.core.app import App
from sinewy.input.events import Press, Release
from sinewy.input.plugin import InputPlugin
from sinewy.input.sources import ScriptedSource
from sinewy.profile import ProfilePlugin, ProfileReport
from sinewy.render import Camera2D, Recorder, RenderPlugin
from sinewy.render.system import Renderer

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.gl


def test_profile_flag_prints_every_stage_and_system(tmp_path: Path, headless) -> None:
    done = subprocess.run([str(Path(sys.executable).parent / "sinewy"), "run",
                           str(ROOT / "examples" / "orbit.py"), "--headless", "--frames", "30",
                           "--size", "96x64", "--profile"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "profile of the last 30 frames" in out
    stages = [line.split()[0] for line in out.splitlines()
              if line[:1].isalpha() and line.split()[0].isupper()]
    assert stages[:5] == ["INPUT", "UPDATE", "COLLISION", "ANIMATION", "RENDER"]
    assert "sinewy.render.plugin.render_system" in out and " render " in out
    shares = [float(line.split()[-1].rstrip("%")) for line in out.splitlines()
              if line.split() and line.split()[0] in stages]
    assert 0 < sum(shares) <= 100.5
    assert "draw calls a frame" in out and "entities" in out


def _game(*, press_f3_at: tuple[int, ...]) -> tuple[App, Recorder]:
    events = [event for frame in press_f3_at for event in ((frame, Press("f3")),
                                                            (frame + 1, Release("f3")))]
    recorder = Recorder()
    app = App([RenderPlugin(160, 120), InputPlugin(ScriptedSource(events)),
               ProfilePlugin()], headless=True)
    app.insert_resource(recorder)
    app.add_system(lambda app: None)
    app.spawn(Camera2D(clear_color=(0.1, 0.1, 0.1, 1.0)))
    return app, recorder


def _fonts_plugin():
    from sinewy.fonts import FontsPlugin

    return FontsPlugin()


def test_f3_shows_the_overlay_and_hides_it(headless) -> None:
    app, recorder = _game(press_f3_at=(2, 40))
    app.add_plugin(_fonts_plugin())
    assert app.profile is None  # off until asked
    app.run(frames=70)
    assert app.profile is not None and app.profile.frames > 0
    shown, hidden = recorder.frames[35], recorder.frames[69]
    background = np.array([0.1 * 255] * 3)
    assert np.abs(shown[:20, :100].astype(float) - background).max() > 100  # text at the top
    assert np.abs(hidden.astype(float) - background).max() <= 1  # hidden again
    report = app.resource(ProfileReport)
    assert report.frames > 0 and report.draw_calls[:report.frames].max() >= 1
    assert np.isnan(report.gpu_ms[:report.frames]).all()  # GPU timing only when asked


def test_gpu_time_when_asked(headless) -> None:
    app = App([RenderPlugin(64, 48), ProfilePlugin(table=True, gpu=True)], headless=True)
    app.spawn(Camera2D(clear_color=(0, 0, 0, 1)))
    app.run(frames=12)
    report = app.resource(ProfileReport)
    measured = report.gpu_ms[:report.frames]
    assert np.isfinite(measured[3:]).all() and (measured[3:] >= 0).all()
    assert app.resource(Renderer).draw_calls == report.draw_calls[report.frames - 1]
