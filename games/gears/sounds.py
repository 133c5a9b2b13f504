"""The game's sounds, synthesised at start with the audio plugin's ``synth`` (no sound files):
footsteps (sent by the animation graphs' events), a jump, the punch's swing, a knock-out, the
hero being hit, a gear picked up, the level cleared, the game over, and a music loop.

``play(app, name)`` does nothing in an App without the audio plugin: the game runs silently.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sinewy.core import App

RATE = 48000
BEAT = 0.25  # s: the music's eighth note (120 beats a minute)
# the music: a bass line and an arpeggio over i - VI - III - VII in A minor, two bars each
CHORDS = ((57, 60, 64), (53, 57, 60), (48, 52, 55), (55, 59, 62))


def _note(midi: int) -> float:
    return 440.0 * 2 ** ((midi - 69) / 12)


def synthesise(rate: int = RATE) -> dict[str, tuple[np.ndarray, float, int]]:
    """Every sound as (mono samples in [-1, 1], volume, polyphony)."""
    from sinewy.audio import synth

    def shaped(samples: np.ndarray, attack: float, release: float) -> np.ndarray:
        shaped = synth.envelope(samples, attack=attack, release=release, rate=rate)
        return (shaped / max(float(np.abs(shaped).max()), 1e-9)).astype(np.float32)

    def thump(duration: float, seed: int, cutoff: float) -> np.ndarray:
        noise = synth.noise(duration, seed=seed, rate=rate)
        width = max(int(rate / cutoff), 1)
        smooth = np.convolve(noise, np.ones(width) / width, "same")
        return (smooth * np.exp(-np.linspace(0, 7, len(smooth)))).astype(np.float32)

    def chime(midis: tuple[int, ...], each: float) -> np.ndarray:
        notes = [synth.envelope(synth.tone(_note(m), each * 2, shape="triangle", rate=rate),
                                attack=0.002, release=each * 1.5, rate=rate) for m in midis]
        out = np.zeros(synth.frames(each * (len(midis) + 1), rate), np.float32)
        for k, note in enumerate(notes):
            start = synth.frames(each * k, rate)
            out[start:start + len(note)] += note[:len(out) - start]
        return out

    return {
        "step": (shaped(thump(0.07, 1, 500), 0.001, 0.04), 0.25, 4),
        "jump": (shaped(synth.sweep(220, 520, 0.16, shape="triangle", rate=rate), 0.003, 0.08),
                 0.3, 1),
        "swing": (shaped(thump(0.18, 2, 2500), 0.03, 0.1), 0.35, 2),
        "bonk": (shaped(synth.sweep(320, 70, 0.25, shape="square", rate=rate) * 0.5
                        + thump(0.25, 3, 800), 0.001, 0.15), 0.45, 3),
        "hit": (shaped(thump(0.35, 4, 1200) + synth.sweep(600, 90, 0.35, rate=rate) * 0.6,
                       0.001, 0.2), 0.55, 1),
        "gear": (shaped(chime((76, 83, 88), 0.05), 0.001, 0.08), 0.35, 3),
        "cleared": (shaped(chime((69, 73, 76, 81, 85, 88), 0.08), 0.001, 0.2), 0.45, 1),
        "over": (shaped(chime((69, 65, 62, 57), 0.18), 0.002, 0.3), 0.5, 1),
        "music": (music(rate), 0.3, 1),
    }


def music(rate: int = RATE) -> np.ndarray:
    """A 16-second loop: a square bass on the beats and a triangle arpeggio above it."""
    from sinewy.audio import synth

    bar = 8 * BEAT
    out = np.zeros(synth.frames(bar * 2 * len(CHORDS), rate), np.float32)
    for index, chord in enumerate(CHORDS):
        for eighth in range(16):
            start = synth.frames((index * 16 + eighth) * BEAT, rate)
            pitch = chord[(0, 1, 2, 1)[eighth % 4]] + 12
            note = synth.envelope(synth.tone(_note(pitch), BEAT, shape="triangle", rate=rate),
                                  attack=0.004, release=BEAT * 0.7, rate=rate) * 0.35
            if eighth % 2 == 0:
                bass = synth.envelope(synth.tone(_note(chord[0] - 12), BEAT * 1.8,
                                                 shape="square", rate=rate),
                                      attack=0.005, release=BEAT, rate=rate) * 0.25
                out[start:start + len(bass)] += bass[:len(out) - start]
            out[start:start + len(note)] += note[:len(out) - start]
    return (out / max(float(np.abs(out).max()), 1e-9)).astype(np.float32)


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
    """STARTUP: synthesise the sounds when the App has the audio plugin, start the music."""
    try:
        from sinewy.audio import Audio
    except ImportError:
        return
    if app.has_resource(Audio):
        sounds = Sounds.make(app.resource(Audio))
        app.insert_resource(sounds)
        sounds.audio.play_music(sounds.sounds["music"])


def play(app: App, name: str, pan: float = 0.0) -> Any:
    """Start sound ``name``; returns its voice (None without audio)."""
    if not app.has_resource(Sounds):
        return None
    sounds = app.resource(Sounds)
    return sounds.audio.play(sounds.sounds[name], pan=pan)
