"""The code of docs/audio.md and packages/audio/README.md, run as written."""

from __future__ import annotations

import re
import wave
from pathlib import Path

import numpy as np
import pytest
from audio_inputs import RATE, ogg_file, pcm_wav, sine_pcm
from sinewy.audio import Audio, AudioPlugin, NullSink
from sinewy.core.app import App, Stage

ROOT = Path(__file__).resolve().parents[2]


def python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.DOTALL)


@pytest.fixture
def game_dir(tmp_path: Path) -> Path:
    (tmp_path / "sounds").mkdir()
    pcm_wav(tmp_path / "sounds" / "boom.wav", sine_pcm(110.0, 0.3))
    ogg_file(tmp_path / "sounds" / "march.ogg", 0.3 * np.sin(np.arange(RATE // 2) / 20))
    return tmp_path


def run_game(namespace: dict, game_dir: Path, frames: int, *extra) -> tuple[App, np.ndarray]:
    heard: list[np.ndarray] = []
    app = App([AudioPlugin(NullSink(lambda block: heard.append(block.copy())))],
              headless=True, game_dir=game_dir)
    namespace["setup"](app)
    for system, stage in extra:
        app.add_system(system, stage)
    app.run(frames=frames)
    return app, np.concatenate(heard)


def test_the_readme_example_plays_its_zap_and_music(game_dir: Path) -> None:
    [block] = python_blocks(ROOT / "packages" / "audio" / "README.md")
    namespace: dict = {}
    exec(block, namespace)
    app, heard = run_game(namespace, game_dir, 60)
    march = app.resource(Audio).load("sounds/march.ogg")
    looped = np.tile(march.samples, (2, 1))[:len(heard)]
    zap = heard - looped  # over after 0.18 s; before, panned left: gains 1.307 and 0.541
    assert not zap[round(0.18 * RATE):].any() and np.abs(zap).max() > 0.1
    np.testing.assert_allclose(zap[:, 0] * (2 - 2**0.5) ** 0.5, zap[:, 1] * (2 + 2**0.5) ** 0.5,
                               atol=1e-6)


def test_the_docs_game_plays_music_in_its_state_and_shots_from_update(game_dir: Path) -> None:
    game = python_blocks(ROOT / "docs" / "audio.md")[0]
    namespace: dict = {"fire_pressed": lambda app: app.time.frame % 4 == 0,
                       "cannon_pan": lambda app: 0.5}
    exec(game, namespace)
    screen = namespace["Screen"]

    def script(app: App) -> None:
        if app.time.frame in (3, 30):
            app.set_state(screen.PLAYING if app.time.frame == 3 else screen.TITLE)

    app, heard = run_game(namespace, game_dir, 40, (script, Stage.UPDATE))
    audio, sounds = app.resource(Audio), app.resource(namespace["Sounds"])
    last_shot_ends = 28 * 800 + sounds.shot.frames  # music stopped at frame 31, before it
    assert not heard[:4 * 800].any() and not heard[last_shot_ends:].any()
    assert np.abs(heard[4 * 800:last_shot_ends]).min(axis=1).max() > 0
    assert sounds.shot.polyphony == 2 and sounds.boom.volume == 0.8
    assert audio.voices() == [] and sounds.shot.duration == pytest.approx(0.18)


def test_the_docs_effects_are_in_range_and_written(tmp_path: Path, monkeypatch) -> None:
    effects = python_blocks(ROOT / "docs" / "audio.md")[1]
    (tmp_path / "sounds").mkdir()
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(effects, namespace)
    made = [namespace["shot"], namespace["boom"], namespace["ufo"], *namespace["beat"]]
    for samples in made:
        assert samples.dtype == np.float32 and 0.1 < np.abs(samples).max() <= 1.0
    with wave.open(str(tmp_path / "sounds" / "boom.wav"), "rb") as back:
        assert (back.getnframes(), back.getframerate()) == (RATE // 2, RATE)
