"""Hot reload of sound files in a watching App: a changed WAV's samples replace those of its
Sound (the same object, its volume kept) and the music playing it goes on with them; a broken
file keeps the old samples, with one error."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from audio_inputs import RATE, pcm_wav
from sinewy.audio import Audio, AudioPlugin, NullSink
from sinewy.core.app import App, Order, Stage
from sinewy.core.watch import Watcher, poll_watched


def replace_wav(path: Path, pcm: np.ndarray, step: int) -> np.ndarray:
    """Write a WAV beside ``path`` and move it over, with a new time; its float samples."""
    part = path.with_name("new.wav")
    samples = pcm_wav(part, pcm)
    os.utime(part, ns=(step * 10**9, step * 10**9))
    os.replace(part, path)
    return samples


def test_a_changed_sound_plays_its_new_samples(tmp_path: Path, capsys) -> None:
    path = tmp_path / "hum.wav"
    replace_wav(path, np.full(RATE // 10, 4000), 1)
    blocks: list[np.ndarray] = []
    app = App([AudioPlugin(NullSink(lambda block: blocks.append(block.copy())))],
              headless=True, game_dir=tmp_path)
    app.insert_resource(Watcher(interval=0.0))
    app.add_system(poll_watched, Stage.INPUT, order=Order.FIRST)
    app.build()
    audio = app.resource(Audio)
    hum = audio.load("hum.wav", volume=0.5)
    audio.play_music(hum)
    for _ in range(10):
        app.update()
    np.testing.assert_allclose(blocks[-1], 0.5 * 4000 / 32768, atol=1e-6)

    new = replace_wav(path, np.stack([np.full(RATE // 7, -2000), np.full(RATE // 7, 1000)], 1),
                      2)
    for _ in range(3):
        app.update()
    assert hum is audio.load("hum.wav") and hum.volume == 0.5 and hum.frames == RATE // 7
    np.testing.assert_allclose(hum.samples, new, atol=1e-6)
    np.testing.assert_allclose(blocks[-1], np.broadcast_to(0.5 * np.array([-2000, 1000]) / 32768,
                                                           blocks[-1].shape), atol=1e-6)
    assert audio.music is not None and audio.music.sound is hum  # the loop went on

    path.with_name("new.wav").write_bytes(b"RIFF, but no more")
    os.replace(path.with_name("new.wav"), path)
    for _ in range(3):
        app.update()
    np.testing.assert_allclose(hum.samples, new, atol=1e-6)
    assert capsys.readouterr().err.count("hum.wav: not reloaded, kept the previous one") == 1
    app.shutdown()
