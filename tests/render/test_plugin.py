"""The plugin through ``sinewy run``: --headless --frames N --record out.gif, --size."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.core.app import App, Stage, Window
from sinewy.core.cli import main
from sinewy.render.plugin import RenderPlugin, RenderSettings
from sinewy.render.transform import Transforms

pytestmark = pytest.mark.gl

GAME = "from render_scenes import spinning as setup  # noqa: F401\n"


def test_run_records_an_animated_gif(tmp_path: Path) -> None:
    game = tmp_path / "game.py"
    game.write_text(GAME)
    out = tmp_path / "out.gif"
    status = main(["run", str(game), "--headless", "--frames", "6", "--plugins", "render",
                   "--record", str(out)])
    assert status == 0
    with Image.open(out) as gif:
        assert gif.size == (640, 480)
        frames, durations = [], []
        for index in range(gif.n_frames):
            gif.seek(index)
            frames.append(np.asarray(gif.convert("RGB"), np.int16))
            durations.append(gif.info["duration"])
    # Pillow merges a frame identical to the one before it (the first two here) into one
    # longer frame, so count time: 6 frames of 20 ms (GIF's fastest reliable rate)
    assert len(frames) >= 4 and sum(durations) == 6 * 20
    assert np.abs(frames[-1] - frames[0]).mean() > 0.1  # the cube turns between frames


def test_run_records_a_png_of_the_chosen_size(tmp_path: Path) -> None:
    game = tmp_path / "game.py"
    game.write_text(GAME)
    out = tmp_path / "last.png"
    status = main(["run", str(game), "--headless", "--frames", "2", "--plugins", "render",
                   "--record", str(out), "--size", "160x90"])
    assert status == 0
    with Image.open(out) as image:
        assert image.size == (160, 90)


def test_bad_record_and_size_options(tmp_path: Path, capsys) -> None:
    game = tmp_path / "game.py"
    game.write_text(GAME)
    with pytest.raises(SystemExit):
        main(["run", str(game), "--headless", "--plugins", "render", "--size", "wide"])
    assert "expected WIDTHxHEIGHT" in capsys.readouterr().err
    status = main(["run", str(game), "--headless", "--frames", "1", "--plugins", "render",
                   "--record", str(tmp_path / "movie.mp4")])
    assert status == 2 and "expected a .gif or .png" in capsys.readouterr().err
    assert not (tmp_path / "movie.mp4").exists()


def test_resources_of_a_headless_app() -> None:
    app = App(plugins=[RenderPlugin(64, 32)], headless=True)
    seen = []
    app.add_system(lambda app: seen.append(app.resource(Window)), Stage.RENDER)
    app.run(frames=1)
    assert seen[0].handle is None and (seen[0].width, seen[0].height) == (64, 32)
    assert app.resource(RenderSettings).width == 64
    assert len(app.resource(Transforms)) == 0


def test_a_size_or_record_target_that_cannot_work_fails_before_the_run(
    tmp_path: Path, capsys
) -> None:
    game = tmp_path / "game.py"
    game.write_text(GAME)
    with pytest.raises(SystemExit):
        main(["run", str(game), "--headless", "--plugins", "render", "--size", "100000x100000"])
    assert "--size '100000x100000': expected WIDTHxHEIGHT of at most 16384" in (
        capsys.readouterr().err
    )
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for target in (blocker / "out.png", tmp_path / "folder.gif"):
        (tmp_path / "folder.gif").mkdir(exist_ok=True)
        status = main(["run", str(game), "--headless", "--frames", "1", "--plugins", "render",
                       "--record", str(target)])
        err = capsys.readouterr().err
        assert status == 2 and f"--record {target}: cannot write" in err, err


def test_a_frame_larger_than_the_driver_allows_is_a_clear_error() -> None:
    from sinewy.render.context import RenderContext, RenderContextError

    with pytest.raises(RenderContextError, match=r"size 100000x10: .*at most \d+"):
        RenderContext.create(100000, 10, headless=True)


def test_a_gif_of_slow_steps_lasts_as_long_as_they_do(tmp_path: Path) -> None:
    game = tmp_path / "game.py"
    game.write_text(GAME)
    out = tmp_path / "slow.gif"
    status = main(["run", str(game), "--headless", "--frames", "2", "--plugins", "render",
                   "--fixed-dt", "2.5", "--record", str(out)])
    assert status == 0
    with Image.open(out) as gif:  # (Pillow merges identical frames: count time)
        durations = []
        for index in range(gif.n_frames):
            gif.seek(index)
            durations.append(gif.info["duration"])
    assert sum(durations) == 2 * 2500
