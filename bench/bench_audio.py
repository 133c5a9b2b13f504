"""Benchmarks of sinewy.audio's mixer: one block of 32 voices against the same mix in plain numpy
over contiguous float32 ``(frames, 2)`` samples (one in-place multiply and add per voice into a
scratch block: the best a numpy user writes), and against real time (the block's duration: the
most a device thread may spend on it); and one ``Audio.play`` call from game code. CPU time.

Run: ``.venv/bin/python bench/bench_audio.py``. Values are microseconds.
"""

from __future__ import annotations

import math

import numpy as np
from _common import best_time, record
from sinewy.audio import Audio
from sinewy.audio.mixer import Mixer, pan_gains
from sinewy.audio.sound import Sound

RATE = 48000
FRAMES = 1024  # a device period of 21 ms
VOICES = 32


def sounds(rng: np.random.Generator) -> list[Sound]:
    return [Sound(rng.uniform(-0.1, 0.1, (RATE, 2)).astype(np.float32), RATE, name=f"s{i}",
                  polyphony=VOICES) for i in range(VOICES)]


class NumpyMix:
    """The plain numpy mix over contiguous float32 copies of the samples: per voice, its slice
    times its two channel gains into a scratch block, added in place; clipped at the end."""

    def __init__(self, voices: list[tuple[Sound, float, float]], frames: int) -> None:
        self.voices = [(np.ascontiguousarray(sound.samples, np.float32),
                        (gain * np.asarray(pan_gains(pan))).astype(np.float32))
                       for sound, gain, pan in voices]
        self.scratch = np.empty((frames, 2), np.float32)

    def mix(self, out: np.ndarray, position: int) -> None:
        out[:] = 0
        scratch, end = self.scratch, position + len(out)
        for samples, gains in self.voices:
            np.multiply(samples[position:end], gains, out=scratch)
            out += scratch
        np.clip(out, -1, 1, out=out)


def main() -> None:
    rng = np.random.default_rng(5)
    all_sounds = sounds(rng)
    mixer = Mixer(RATE, max_voices=VOICES)
    plan = [(sound, 0.5, float(rng.uniform(-1, 1))) for sound in all_sounds]
    for sound, gain, pan in plan:
        mixer.play_music(sound) if sound is all_sounds[0] else mixer.play(sound, gain, pan)
    out = np.empty((FRAMES, 2), np.float32)
    mixer.mix(out)  # warm

    def ours() -> None:
        for voice in mixer.voices():
            voice.position = 0  # keep every voice playing, block after block
        mixer.mix(out)

    plain, expected = NumpyMix(plan, FRAMES), np.empty_like(out)
    value = best_time(ours, repeat=9, number=50) * 1e6
    base = best_time(lambda: plain.mix(expected, 0), repeat=9, number=50) * 1e6
    params = {"voices": VOICES, "frames": FRAMES, "rate": RATE}
    record("audio.mix.32voices", value, "us", "contiguous float32 numpy mix", base, params)
    record("audio.mix.32voices.realtime", value, "us", "the block's duration (real time)",
           FRAMES / RATE * 1e6, params)

    audio = Audio(Mixer(RATE, max_voices=VOICES), lambda path, what: path)
    blip = all_sounds[1]
    blip.polyphony = 4

    def play() -> None:
        for _ in range(100):
            audio.play(blip, 0.8, 0.1)

    per_call = best_time(play, repeat=9, number=20) / 100 * 1e6
    frame = 1e6 / 60
    record("audio.play", per_call, "us", "one 60 Hz frame", frame,
           {"polyphony": 4, "playing": len(audio.voices()), "frame_us": math.floor(frame)})


if __name__ == "__main__":
    main()
