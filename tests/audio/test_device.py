"""The device sink on miniaudio's own null backend: a real device thread calls the mixer while
the game's thread plays and stops voices; and the null sink's clock."""

from __future__ import annotations

import sys
import threading
import time

import miniaudio
import numpy as np
import pytest
from audio_inputs import RATE, known_sound
from sinewy.audio import Audio, AudioPlugin, DeviceSink, Mixer, NullSink, VoiceState
from sinewy.core.app import App, Stage


def wait_for(condition, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def test_the_stream_gives_miniaudio_the_mix_as_interleaved_float32() -> None:
    sound = known_sound(20, 3000)
    mixers = [Mixer(RATE), Mixer(RATE)]
    for mixer in mixers:
        mixer.play(sound, 0.7, 0.25)
    stream = DeviceSink()._stream(mixers[0])
    next(stream)
    for frames in (480, 1, 4096, 333):  # one request longer than the preallocated block
        data = bytes(stream.send(frames))
        expected = np.empty((frames, 2), np.float32)
        mixers[1].mix(expected)
        assert len(data) == frames * 8
        np.testing.assert_array_equal(np.frombuffer(data, "<f4"), expected.reshape(-1))


def test_a_device_thread_mixes_while_the_game_thread_plays_and_stops() -> None:
    mixer = Mixer(RATE, max_voices=6)
    sink = DeviceSink(buffer_ms=5, backends=[miniaudio.Backend.NULL])
    sink.open(mixer)
    try:
        assert sink.name == "Null"
        short = known_sound(21, RATE // 50, polyphony=3)  # 20 ms
        voices = []
        for i in range(3000):  # the game thread hammers the shared state
            voices.append(mixer.play(short, volume=0.5, pan=(i % 21) / 10 - 1))
            if i % 7 == 0:
                mixer.stop(voices[i // 2])
            if i % 50 == 0:
                mixer.stop(short)
            playing = mixer.voices()
            assert len(playing) <= 3  # the sound's polyphony, whatever the thread is doing
        last = voices[-1]
        assert wait_for(lambda: last.state is VoiceState.FINISHED)
        assert {v.state for v in voices} <= {VoiceState.FINISHED, VoiceState.STOPPED,
                                              VoiceState.STOLEN}
        assert mixer.voices() == []
        sink.pump(0.0)  # no error came from the device thread
    finally:
        sink.close()


def test_an_error_on_the_device_thread_is_raised_in_the_app_thread() -> None:
    class Broken(Mixer):
        def mix(self, out: np.ndarray) -> None:
            raise ZeroDivisionError("planted")

    sink = DeviceSink(buffer_ms=5, backends=[miniaudio.Backend.NULL])
    sink.open(Broken(RATE))
    try:
        assert wait_for(lambda: sink.error is not None)
        with pytest.raises(RuntimeError, match="audio: mixing failed on the Null device thread: "
                                               "ZeroDivisionError"):
            sink.pump(0.0)
    finally:
        sink.close()


def test_an_app_plays_on_a_device_thread() -> None:
    """The plugin with a device: music keeps looping across frames of a windowless App."""
    sink = DeviceSink(buffer_ms=5, backends=[miniaudio.Backend.NULL])
    app = App([AudioPlugin(sink)])
    music = []

    def start(app: App) -> None:
        audio = app.resource(Audio)
        music.append(audio.play_music(audio.from_samples(np.zeros(100), name="hum")))

    app.add_system(start, Stage.STARTUP)
    app.add_system(lambda app: time.sleep(0.002), Stage.UPDATE)
    app.startup()
    try:
        for _ in range(20):
            app.update()
        assert app.resource(Audio).output == "Null"
        assert wait_for(lambda: music[0].position != 0) and music[0].playing
    finally:
        app.shutdown()
    assert sink._device is None and music[0].state is VoiceState.STOPPED


def test_the_null_sink_keeps_the_clock_and_skips_a_long_stall() -> None:
    mixer = Mixer(RATE)
    sizes: list[int] = []
    sink = NullSink(lambda block: sizes.append(len(block)))
    sink.open(mixer)
    long = known_sound(22, 10 * RATE)
    voice = mixer.play(long)
    sink.pump(1 / 60)
    sink.pump(2 / 60)
    assert sum(sizes) == 1600 and voice.position == 1600
    sink.pump(7.0)  # the App stalled for seconds: one second is mixed, the rest skipped
    assert voice.position == 1600 + RATE and max(sizes) <= 2048
    sink.close()
    with pytest.raises(RuntimeError, match=r"NullSink\.pump: the sink is not open"):
        sink.pump(8.0)


def test_the_lock_keeps_a_mix_whole() -> None:
    """A play from another thread lands before or after one ``mix`` call, never inside it:
    the call holds the lock (threads are switched every 10 microseconds here, to try)."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-5)
    try:
        for _ in range(5):
            mixer = Mixer(RATE)
            loop = known_sound(23, 3001)
            started = threading.Event()
            out = np.empty((400 * 2048, 2), np.float32)

            def mix(mixer: Mixer = mixer, started: threading.Event = started,
                    out: np.ndarray = out) -> None:
                started.set()
                mixer.mix(out)

            worker = threading.Thread(target=mix)
            worker.start()
            started.wait()
            voice = mixer.play_music(loop)
            worker.join()
            assert voice.position in (0, len(out) % loop.frames)
    finally:
        sys.setswitchinterval(interval)
