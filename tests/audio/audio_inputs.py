"""Inputs of the audio tests, written by other code than sinewy's: WAV files by the
stdlib's ``wave``, Ogg Vorbis files by libsndfile (``soundfile``), and sounds of known samples."""

from __future__ import annotations

import math
import wave
from pathlib import Path

import numpy as np
import soundfile
from sinewy.audio.sound import Sound

RATE = 48000


def pcm_wav(path: Path, pcm: np.ndarray, rate: int = RATE) -> np.ndarray:
    """Write int16 ``pcm`` ((n,) mono or (n, 2)) as a WAV file with the stdlib; returns the
    float samples a decoder must give, ``pcm / 32768``."""
    pcm = np.asarray(pcm, dtype="<i2")
    with wave.open(str(path), "wb") as out:
        out.setnchannels(1 if pcm.ndim == 1 else pcm.shape[1])
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(pcm.tobytes())
    return pcm.astype(np.float64) / 32768.0


def ogg_file(path: Path, samples: np.ndarray, rate: int = RATE, subtype: str = "VORBIS") -> Path:
    """Write float ``samples`` as an Ogg file with libsndfile (Vorbis unless ``subtype``)."""
    soundfile.write(str(path), samples, rate, format="OGG", subtype=subtype)
    return path


def known_sound(seed: int, frames: int, *, amplitude: float = 0.4, **defaults) -> Sound:
    """A stereo Sound of seeded random samples (the mixer tests' sources)."""
    rng = np.random.default_rng(seed)
    samples = rng.uniform(-amplitude, amplitude, (frames, 2)).astype(np.float32)
    return Sound(samples, RATE, name=f"known{seed}", **defaults)

def sine_pcm(frequency: float = 440.0, seconds: float = 0.25, rate: int = RATE) -> np.ndarray:
    """A sine at half scale as int16, computed with ``math`` sample by sample."""
    return np.array([round(16384 * math.sin(2 * math.pi * frequency * i / rate))
                     for i in range(round(seconds * rate))], dtype="<i2")
