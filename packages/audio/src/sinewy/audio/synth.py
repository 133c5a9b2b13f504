"""Sound synthesis for a game's own effects: tones, sweeps, noise and envelopes as float32
numpy arrays in [-1, 1] (mono, one sample per entry), and a 16-bit WAV writer.

A game makes its sounds at start (``Audio.from_samples``) or in a script that writes WAV files
(``write_wav``)::

    from sinewy.audio import synth

    zap = synth.envelope(synth.sweep(1400, 180, 0.18, shape="square"), attack=0.002,
                         release=0.12) * 0.5
    synth.write_wav("sounds/zap.wav", zap)

Every function takes ``rate`` (samples per second, 48000 by default, the mixer's rate).
"""

from __future__ import annotations

import io
import math
import os
import wave
from collections.abc import Callable

import numpy as np
from sinewy.core.fileio import write_atomic

RATE = 48000

SHAPES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "sine": np.sin,
    "square": lambda phase: np.where(np.sin(phase) >= 0.0, 1.0, -1.0),
    "triangle": lambda phase: 2.0 / np.pi * np.arcsin(np.sin(phase)),
    "saw": lambda phase: 2.0 * ((phase / (2.0 * np.pi)) % 1.0) - 1.0,
}
"""Waveforms of a phase in radians, each with period 2 pi and peak 1."""


def frames(duration: float, rate: int = RATE) -> int:
    """The number of samples of ``duration`` seconds (rounded to the nearest)."""
    if not (math.isfinite(duration) and duration >= 0.0):
        raise ValueError(f"duration must be a finite number of seconds >= 0, got {duration!r}")
    return round(duration * rate)


def tone(frequency: float, duration: float, *, shape: str = "sine", amplitude: float = 1.0,
         rate: int = RATE) -> np.ndarray:
    """A steady ``frequency`` Hz wave of ``shape`` (``SHAPES``), starting at phase 0."""
    return sweep(frequency, frequency, duration, shape=shape, amplitude=amplitude, rate=rate)


def sweep(start: float, end: float, duration: float, *, shape: str = "sine",
          curve: str = "exponential", amplitude: float = 1.0, rate: int = RATE) -> np.ndarray:
    """A wave whose frequency goes from ``start`` to ``end`` Hz over ``duration``:
    ``curve="exponential"`` (equal musical steps per second; both frequencies > 0) or
    ``"linear"``. The phase is the exact integral of the frequency, so there are no clicks."""
    wave_of = _shape(shape)
    if curve not in ("exponential", "linear"):
        raise ValueError(f"curve must be 'exponential' or 'linear', got {curve!r}")
    if curve == "exponential" and min(start, end) <= 0:
        raise ValueError(f"an exponential sweep needs frequencies > 0, got {start} -> {end} Hz")
    count = frames(duration, rate)
    t = np.arange(count, dtype=np.float64) / rate
    span = max(duration, 1.0 / rate)
    if start == end:
        phase = 2.0 * np.pi * start * t
    elif curve == "linear":
        phase = 2.0 * np.pi * (start * t + (end - start) * t * t / (2.0 * span))
    else:
        growth = math.log(end / start)
        phase = 2.0 * np.pi * start * span / growth * np.expm1(growth * t / span)
    return (amplitude * wave_of(phase)).astype(np.float32)


def noise(duration: float, *, amplitude: float = 1.0, seed: int = 0, rate: int = RATE
          ) -> np.ndarray:
    """White noise, uniform in [-amplitude, amplitude], the same for the same ``seed``."""
    rng = np.random.default_rng(seed)
    return (amplitude * rng.uniform(-1.0, 1.0, frames(duration, rate))).astype(np.float32)


def envelope(samples: np.ndarray, *, attack: float = 0.005, decay: float = 0.0,
             sustain: float = 1.0, release: float = 0.0, rate: int = RATE) -> np.ndarray:
    """``samples`` shaped by a linear ADSR envelope over their length: up from 0 to 1 in
    ``attack`` seconds, down to ``sustain`` in ``decay``, held, and down to 0 over the last
    ``release`` seconds (which ends at exactly 0, so the sound ends without a click). Phases
    longer than the sound are cut at its end."""
    if not 0.0 <= sustain <= 1.0:
        raise ValueError(f"sustain must be a level in [0, 1], got {sustain!r}")
    samples = np.asarray(samples, dtype=np.float32)
    count = len(samples)
    t = np.arange(count, dtype=np.float64) / rate
    a, d, r = (frames(x, rate) / rate for x in (attack, decay, release))
    level = np.full(count, sustain)
    if d:
        early = t < a + d
        level[early] = 1.0 - (1.0 - sustain) * (t[early] - a) / d
    if a:
        early = t < a
        level[early] = t[early] / a
    if r:  # a ramp from 1 to exactly 0 at the last sample scales the level
        level *= np.clip(((count - 1) / rate - t) / r, 0.0, 1.0)
    shaped = samples * level.astype(np.float32).reshape((count,) + (1,) * (samples.ndim - 1))
    return shaped.astype(np.float32)


def silence(duration: float, *, rate: int = RATE) -> np.ndarray:
    return np.zeros(frames(duration, rate), np.float32)


def to_pcm16(samples: np.ndarray) -> np.ndarray:
    """``samples`` in [-1, 1] as int16 (clipped to full scale, then ``round(s * 32767)``)."""
    samples = np.asarray(samples, dtype=np.float64)
    if not np.isfinite(samples).all():
        raise ValueError("samples must be finite (found NaN or infinity)")
    return np.round(np.clip(samples, -1.0, 1.0) * 32767.0).astype("<i2")


def write_wav(path: str | os.PathLike[str], samples: np.ndarray, *, rate: int = RATE) -> None:
    """Write ``samples`` (``(n,)`` mono or ``(n, 2)`` stereo, in [-1, 1]) as a 16-bit PCM WAV
    file, atomically (a failed write leaves no half-written file)."""
    samples = np.asarray(samples)
    if samples.ndim not in (1, 2) or (samples.ndim == 2 and samples.shape[1] not in (1, 2)):
        raise ValueError(f"{path}: samples must have shape (n,) or (n, 1|2), got {samples.shape}")
    pcm = to_pcm16(samples)
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as out:
        out.setnchannels(1 if pcm.ndim == 1 else pcm.shape[1])
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(pcm.tobytes())
    write_atomic(path, buffer.getvalue())


def _shape(name: str) -> Callable[[np.ndarray], np.ndarray]:
    try:
        return SHAPES[name]
    except KeyError:
        raise ValueError(f"unknown wave shape {name!r}; expected one of {sorted(SHAPES)}"
                         ) from None
