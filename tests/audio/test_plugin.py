"""The plugin in an App, used as docs/audio.md teaches: sounds made at STARTUP, music on entering
a state, shots from an UPDATE system; the null sink's output frame by frame against the
independent mix of what the game played; the one warning without a device."""

from __future__ import annotations

import enum
import logging
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import miniaudio
import numpy as np
import pytest
from audio_inputs import RATE, ogg_file, pcm_wav, sine_pcm
from sinewy.audio import Audio, AudioPlugin, NullSink, Sound, VoiceState, synth
from sinewy.audio.mixer import pan_gains
from sinewy.core.app import App, OnEnter, OnExit, Stage, in_state
from sinewy.core.plugin import DefaultPlugins

PER_FRAME = RATE // 60  # headless: each frame is exactly 1/60 s, 800 frames of sound


class Screen(enum.Enum):
    TITLE = enum.auto()
    PLAYING = enum.auto()


@dataclass
class Sounds:
    shot: Sound
    boom: Sound


def game(app: App, schedule: dict[int, tuple]) -> dict[str, list]:
    """The game of docs/audio.md, with the frames of its shots scripted: sounds at STARTUP,
    music from entering PLAYING to leaving it, shots from UPDATE while PLAYING."""
    seen: dict[str, list] = {"voices": [], "playing": []}

    def make_sounds(app: App) -> None:
        audio = app.resource(Audio)
        shot = synth.envelope(synth.sweep(1400, 180, 0.18, shape="square"), release=0.12) * 0.4
        app.insert_resource(Sounds(shot=audio.from_samples(shot, name="shot", polyphony=2),
                                   boom=audio.load("sounds/boom.wav", volume=0.8)))

    def start_music(app: App) -> None:
        app.resource(Audio).play_music("sounds/march.ogg")

    def stop_music(app: App) -> None:
        app.resource(Audio).stop_music()

    def fire(app: App) -> None:
        action = schedule.get(app.time.frame)
        if action is not None:
            name, pan = action
            seen["voices"].append(app.resource(Audio).play(getattr(app.resource(Sounds), name),
                                                           pan=pan))

    def script(app: App) -> None:
        if app.time.frame in (4, 40):
            app.set_state(Screen.PLAYING if app.time.frame == 4 else Screen.TITLE)
        seen["playing"].append([voice.playing for voice in seen["voices"]])

    app.init_state(Screen.TITLE)
    app.add_system(make_sounds, Stage.STARTUP)
    app.add_system(start_music, OnEnter(Screen.PLAYING))
    app.add_system(stop_music, OnExit(Screen.PLAYING))
    app.add_system(fire, Stage.UPDATE, run_if=in_state(Screen.PLAYING))
    app.add_system(script, Stage.UPDATE)
    return seen


@pytest.fixture
def game_dir(tmp_path: Path) -> Path:
    (tmp_path / "sounds").mkdir()
    pcm_wav(tmp_path / "sounds" / "boom.wav", sine_pcm(110.0, 0.3))
    t = np.arange(RATE // 3) / RATE
    ogg_file(tmp_path / "sounds" / "march.ogg", 0.3 * np.sin(2 * np.pi * 220 * t))
    return tmp_path


def test_a_game_over_frames_hears_the_sum_of_what_it_played(game_dir: Path) -> None:
    blocks: list[np.ndarray] = []
    app = App([AudioPlugin(NullSink(lambda block: blocks.append(block.copy())))],
              headless=True, game_dir=game_dir)
    schedule = {10: ("shot", -0.5), 12: ("shot", 0.5), 14: ("shot", 0.0), 20: ("boom", -1.0)}
    seen = game(app, schedule)
    app.run(frames=60)

    got = np.concatenate(blocks)
    assert len(got) == 60 * PER_FRAME
    audio, sounds = app.resource(Audio), app.resource(Sounds)
    shot, boom = sounds.shot, sounds.boom
    music = audio.load("sounds/march.ogg")
    assert shot.frames == round(0.18 * RATE) and boom.frames == round(0.3 * RATE)
    expected = np.zeros((len(got), 2))

    def add(sound: Sound, first: int, end: int, gain: float, pan: float) -> None:
        start, stop = first * PER_FRAME, end * PER_FRAME
        if sound is not music:  # effects end with their samples; the music loops
            stop = min(stop, start + sound.frames)
        index = np.arange(stop - start) % sound.frames
        expected[start:stop] += gain * sound.samples[index] * pan_gains(pan)

    add(shot, 10, 14, 1.0, -0.5)  # stolen at frame 14: polyphony 2
    add(shot, 12, 60, 1.0, 0.5)
    add(shot, 14, 60, 1.0, 0.0)
    add(boom, 20, 60, 0.8, -1.0)
    add(music, 5, 41, 1.0, 0.0)  # entered at frame 5, left at frame 41
    np.testing.assert_allclose(got, np.clip(expected, -1, 1), atol=2e-6)
    np.testing.assert_array_equal(got[41 * PER_FRAME:], 0.0)

    assert [v.state for v in seen["voices"]] == [VoiceState.STOLEN] + [VoiceState.FINISHED] * 3
    # what the game saw each frame: a voice plays from its frame until its end was mixed
    playing = seen["playing"]
    assert playing[13] == [True, True] and playing[14] == [False, True, True]
    # the second shot plays sound frames 9600 to 18240, the last of them mixed in frame 22
    assert 12 * PER_FRAME + shot.frames == 18240 <= 23 * PER_FRAME
    assert playing[22][1] and not playing[23][1]
    assert audio.output == "null" and audio.music is None


def test_headless_the_plugin_says_once_that_it_uses_a_null_sink(
    game_dir: Path, caplog: pytest.LogCaptureFixture
) -> None:
    app = App([AudioPlugin()], headless=True, game_dir=game_dir)
    seen = game(app, {frame: ("shot", 0.0) for frame in range(6, 50, 3)})
    with caplog.at_level(logging.WARNING, logger="sinewy.audio"):
        app.run(frames=50)
    warnings = [r.getMessage() for r in caplog.records if r.name == "sinewy.audio"]
    assert warnings == ["sinewy audio: no audio device (the App is headless): sounds are mixed "
                        "into a null sink, silently"]
    assert app.resource(Audio).output == "null"
    states = [v.state for v in seen["voices"]]
    assert VoiceState.STOLEN in states and states[-1] is VoiceState.FINISHED  # with the clock


def test_a_device_that_does_not_open_falls_back_to_the_null_sink(
    game_dir: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def no_device(*args, **kwargs):
        raise miniaudio.MiniaudioError("failed to init device", -401)

    monkeypatch.setattr(miniaudio, "PlaybackDevice", no_device)
    app = App([AudioPlugin()], game_dir=game_dir)  # not headless: it tries the device
    game(app, {3: ("boom", 0.0)})
    with caplog.at_level(logging.WARNING, logger="sinewy.audio"):
        app.run(frames=8)
    assert [r.getMessage() for r in caplog.records if r.name == "sinewy.audio"] == [
        "sinewy audio: no audio device (miniaudio could not open a playback device (result "
        "-401)): sounds are mixed into a null sink, silently"]
    assert app.resource(Audio).output == "null"


def test_the_plugin_is_found_through_its_entry_point() -> None:
    import importlib.metadata

    app = App(discover=True, headless=True)
    app.build()
    plugin = app.plugin("audio")
    assert isinstance(plugin, AudioPlugin)
    assert (plugin.distribution, plugin.version) == (
        "sinewy-audio", importlib.metadata.version("sinewy-audio"))
    assert isinstance(app.resource(Audio), Audio)
    assert any(isinstance(p, AudioPlugin) for p in DefaultPlugins().plugins())


GAME = '''
from sinewy.audio import Audio, synth
from sinewy.core.app import App, Stage

def setup(app: App) -> None:
    def start(app: App) -> None:
        audio = app.resource(Audio)
        audio.play(audio.from_samples(synth.tone(440, 0.05)))

    def every_frame(app: App) -> None:
        app.resource(Audio).play(app.resource(Audio).from_samples(synth.noise(0.01)))

    def report(app: App) -> None:
        print("output", app.resource(Audio).output)

    app.add_system(start, Stage.STARTUP)
    app.add_system(every_frame, Stage.UPDATE)
    app.add_system(report, Stage.SHUTDOWN)
'''


@pytest.mark.parametrize("headless", [True, False])
def test_sinewy_run_says_it_once_on_stderr_and_nothing_else(tmp_path: Path,
                                                           headless: bool) -> None:
    """Without a device (or headless), one line on stderr; the C libraries' probing pages
    (ALSA's) are not shown. Where the machine has a device, it plays and says nothing."""
    (tmp_path / "game.py").write_text(GAME)
    sinewy = Path(sys.executable).with_name("sinewy")
    command = [str(sinewy), "run", str(tmp_path / "game.py"), "--plugins", "audio",
               "--frames", "30", *(["--headless"] if headless else [])]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    output = done.stdout.split()[-1]
    if output == "null":
        reason = ("the App is headless" if headless else
                  "miniaudio could not open a playback device (result ")
        lines = done.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"sinewy audio: no audio device ({reason}")
    else:
        assert not headless and done.stderr == ""


def test_importing_the_package_loads_none_of_its_modules() -> None:
    code = ("import sys, sinewy.audio; print(sorted(m for m in sys.modules "
            "if m.startswith('sinewy.') and m.count('.') > 1))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.strip()
    assert loaded == "['sinewy.core.exports']"
    import sinewy.audio

    assert sinewy.audio.AudioPlugin is AudioPlugin and "AudioPlugin" in sinewy.audio.__all__
