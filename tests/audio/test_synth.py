"""The synthesis module against sample-by-sample formulas, FFT peaks and numeric integrals,
and its WAV writer read back with the stdlib."""

from __future__ import annotations

import math
import os
import wave

import numpy as np
import pytest
from sinewy.audio import synth

RATE = synth.RATE


def peak_frequency(samples: np.ndarray, rate: int = RATE) -> float:
    spectrum = np.abs(np.fft.rfft(samples * np.hanning(len(samples))))
    return float(np.fft.rfftfreq(len(samples), 1 / rate)[np.argmax(spectrum)])


def test_tones_follow_their_formulas_sample_by_sample() -> None:
    f = 441.0  # 48000 / 441 is not a whole number of samples per period
    n = synth.frames(0.02)
    per_sample = {
        "sine": [math.sin(2 * math.pi * f * i / RATE) for i in range(n)],
        "square": [1.0 if (f * i / RATE) % 1 < 0.5 else -1.0 for i in range(n)],
        "saw": [2 * ((f * i / RATE) % 1) - 1 for i in range(n)],
        "triangle": [1 - 4 * abs(((f * i / RATE) + 0.25) % 1 - 0.5) for i in range(n)],
    }
    for shape, expected in per_sample.items():
        got = synth.tone(f, 0.02, shape=shape, amplitude=0.5)
        assert got.dtype == np.float32 and got.shape == (n,)
        np.testing.assert_allclose(got, 0.5 * np.array(expected), atol=1e-5, err_msg=shape)
    for shape in synth.SHAPES:
        assert peak_frequency(synth.tone(880.0, 0.5, shape=shape)) == pytest.approx(880, abs=2)


def test_sweeps_have_the_phase_of_their_frequency_integrated() -> None:
    duration = 0.3
    t = np.arange(synth.frames(duration)) / RATE
    for curve, start, end in (("linear", 200.0, 2000.0), ("exponential", 1500.0, 150.0),
                              ("linear", 900.0, 100.0)):
        fine = np.linspace(0, duration, 200_001)
        if curve == "linear":
            frequency = start + (end - start) * fine / duration
        else:
            frequency = start * (end / start) ** (fine / duration)
        steps = (frequency[1:] + frequency[:-1]) / 2 * np.diff(fine)  # trapezoids
        phase = 2 * np.pi * np.interp(t, fine, np.concatenate([[0.0], np.cumsum(steps)]))
        got = synth.sweep(start, end, duration, curve=curve)
        np.testing.assert_allclose(got, np.sin(phase), atol=2e-3, err_msg=curve)
    with pytest.raises(ValueError, match="an exponential sweep needs frequencies > 0"):
        synth.sweep(0.0, 100.0, 0.1)
    with pytest.raises(ValueError, match="curve must be 'exponential' or 'linear'"):
        synth.sweep(10.0, 100.0, 0.1, curve="cubic")
    with pytest.raises(ValueError, match=r"unknown wave shape 'sawtooth'; expected one of \["):
        synth.tone(100.0, 0.1, shape="sawtooth")


def test_noise_is_uniform_seeded_and_bounded() -> None:
    a, b = synth.noise(1.0, amplitude=0.5, seed=3), synth.noise(1.0, amplitude=0.5, seed=3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, synth.noise(1.0, amplitude=0.5, seed=4))
    assert len(a) == RATE and np.abs(a).max() <= 0.5
    assert abs(a.mean()) < 0.01 and a.std() == pytest.approx(0.5 / math.sqrt(3), rel=0.02)


def test_the_envelope_passes_its_corners_and_ends_at_zero() -> None:
    ones = np.ones(synth.frames(1.0), np.float32)
    shaped = synth.envelope(ones, attack=0.1, decay=0.2, sustain=0.5, release=0.4)
    at = {0.0: 0.0, 0.05: 0.5, 0.1: 1.0, 0.2: 0.75, 0.3: 0.5, 0.5: 0.5}
    for seconds, level in at.items():
        assert shaped[round(seconds * RATE)] == pytest.approx(level, abs=1e-4), seconds
    last = len(ones) - 1
    assert shaped[last] == 0.0
    assert shaped[last - round(0.2 * RATE)] == pytest.approx(0.25, abs=1e-4)  # half-way down
    stereo = synth.envelope(np.ones((100, 2)), attack=0.0, release=99 / RATE)
    np.testing.assert_allclose(stereo[:, 0], np.linspace(1, 0, 100), atol=1e-6)
    np.testing.assert_array_equal(stereo[:, 0], stereo[:, 1])
    with pytest.raises(ValueError, match=r"sustain must be a level in \[0, 1\]"):
        synth.envelope(ones, sustain=2.0)
    with pytest.raises(ValueError, match="duration must be a finite number of seconds >= 0"):
        synth.silence(-1.0)


def test_write_wav_writes_16_bit_pcm_the_stdlib_reads(tmp_path) -> None:
    samples = np.array([0.0, 0.5, -0.5, 1.0, -1.0, 1.7, -3.0, 1 / 32767], np.float64)
    synth.write_wav(tmp_path / "mono.wav", samples, rate=22050)
    with wave.open(str(tmp_path / "mono.wav"), "rb") as back:
        assert (back.getnchannels(), back.getsampwidth(), back.getframerate()) == (1, 2, 22050)
        pcm = np.frombuffer(back.readframes(back.getnframes()), "<i2")
    assert pcm.tolist() == [0, 16384, -16384, 32767, -32767, 32767, -32767, 1]
    stereo = np.stack([synth.tone(300, 0.01), synth.noise(0.01)], axis=1)
    synth.write_wav(tmp_path / "two.wav", stereo)
    with wave.open(str(tmp_path / "two.wav"), "rb") as back:
        assert back.getnchannels() == 2
        pcm = np.frombuffer(back.readframes(back.getnframes()), "<i2").reshape(-1, 2)
    np.testing.assert_array_equal(pcm, np.round(stereo.astype(np.float64) * 32767))


def test_write_wav_is_atomic(tmp_path) -> None:
    target = tmp_path / "zap.wav"
    synth.write_wav(target, synth.tone(500, 0.01))
    before = target.read_bytes()
    with pytest.raises(ValueError, match="samples must be finite"):
        synth.write_wav(target, np.array([0.0, np.inf]))
    with pytest.raises(ValueError, match=r"zap.wav: samples must have shape \(n,\) or"):
        synth.write_wav(target, np.zeros((2, 3)))
    assert target.read_bytes() == before
    with pytest.raises(FileNotFoundError, match=r"the folder .*nowhere does not exist"):
        synth.write_wav(tmp_path / "nowhere" / "zap.wav", synth.tone(500, 0.01))
    assert sorted(os.listdir(tmp_path)) == ["zap.wav"]  # no temporary file left behind
