"""The game's sounds, synthesised at start with the audio plugin's ``synth`` (no sound files):
the shot, an alien hit, the cannon's explosion, the four notes of the march, the saucer's
warble while it flies and its hit.

``play(app, name)`` and ``stop(app, voice)`` do nothing in an App without the audio plugin
(``sinewy run --plugins`` without ``audio``): the game runs silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sinewy.core.app import App

from .world import FLIGHT_STEPS, SAUCER_SPEED, WIDTH

RATE = 48000
MARCH_NOTES = (110.0, 98.0, 87.3, 82.4)  # A2, G2, F2, E2: a falling four-note bass line


def synthesise(rate: int = RATE) -> dict[str, tuple[np.ndarray, float, int]]:
    """Every sound as (mono samples in [-1, 1], volume, polyphony)."""
    from sinewy.audio import synth

    def shaped(samples: np.ndarray, attack: float, release: float) -> np.ndarray:
        """Enveloped and scaled to a peak of 1 (each sound's volume sets its loudness)."""
        shaped = synth.envelope(samples, attack=attack, release=release, rate=rate)
        return (shaped / np.abs(shaped).max()).astype(np.float32)

    def falling_noise(duration: float, seed: int, cutoff: float) -> np.ndarray:
        noise = synth.noise(duration, seed=seed, rate=rate)
        width = int(rate / cutoff)  # a moving average: the noise loses its highs
        smooth = np.convolve(noise, np.ones(width) / width, "same")
        return (smooth * np.exp(-np.linspace(0, 5, len(smooth)))).astype(np.float32)

    flight = FLIGHT_STEPS / SAUCER_SPEED / 60
    t = np.arange(synth.frames(flight, rate)) / rate
    warble = 2 * np.pi * np.cumsum(620 + 140 * np.sin(2 * np.pi * 7 * t)) / rate
    sounds = {
        "shoot": (shaped(synth.sweep(1500, 220, 0.14, shape="square", rate=rate), 0.002, 0.1),
                  0.18, 1),
        "hit": (shaped(falling_noise(0.22, 1, 3000) + synth.sweep(900, 120, 0.22, rate=rate)
                       * 0.5, 0.001, 0.12), 0.35, 4),
        "explosion": (shaped(falling_noise(0.9, 2, 900), 0.002, 0.4), 0.5, 1),
        "saucer": (shaped(np.sin(warble).astype(np.float32), 0.05, 0.2), 0.2, 1),
        "saucer_hit": (shaped(synth.sweep(1800, 90, 0.6, shape="triangle", rate=rate), 0.002,
                              0.3), 0.35, 1),
    }
    for index, frequency in enumerate(MARCH_NOTES):
        note = synth.tone(frequency, 0.11, shape="triangle", rate=rate)
        sounds[f"beat{index}"] = (shaped(note, 0.003, 0.08), 0.6, 1)
    return sounds


@dataclass
class Sounds:
    """Resource: the game's sounds, by name, played through the ``Audio`` resource."""

    audio: Any
    sounds: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def make(cls, audio: Any) -> Sounds:
        made = cls(audio)
        for name, (samples, volume, polyphony) in synthesise(audio.rate).items():
            made.sounds[name] = audio.from_samples(samples, rate=audio.rate, name=name,
                                                   volume=volume, polyphony=polyphony)
        return made


def load_sounds(app: App) -> None:
    """STARTUP: synthesise the sounds when the App has the audio plugin."""
    try:
        from sinewy.audio import Audio
    except ImportError:
        return
    if app.has_resource(Audio):
        app.insert_resource(Sounds.make(app.resource(Audio)))


def pan(x: float) -> float:
    """The pan of a sound made at ``x`` on the playfield: left -0.7, right 0.7."""
    return float(np.clip(x / WIDTH * 2 - 1, -1, 1)) * 0.7


def play(app: App, name: str, x: float | None = None) -> Any:
    """Start sound ``name``, panned to ``x`` when given; returns its voice (None without
    audio)."""
    if not app.has_resource(Sounds):
        return None
    sounds = app.resource(Sounds)
    return sounds.audio.play(sounds.sounds[name], pan=0.0 if x is None else pan(x))


def stop(app: App, voice: Any) -> None:
    """Stop a voice that ``play`` returned."""
    if voice is not None and app.has_resource(Sounds):
        app.resource(Sounds).audio.stop(voice)
