"""The ``Audio`` resource: what game systems call to load and play sounds and music."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
from sinewy.audio.mixer import DEFAULT_RATE, Mixer, Voice
from sinewy.audio.sound import (
    DEFAULT_POLYPHONY,
    Sound,
    check_volume,
    read_sound,
    sound_from_samples,
)

PathLike = str | os.PathLike[str]


class Audio:
    """Sound effects and music for an App (inserted by ``AudioPlugin``).

    ``load(path)`` decodes a file once (later loads of the same file give the same ``Sound``);
    ``play(sound, volume=, pan=)`` starts a voice and returns it; ``stop(voice | sound)``;
    ``play_music(path | sound, loop=True)``, ``stop_music()``, ``music_volume``;
    ``master_volume``. ``output`` names where the mix goes (``"null"`` without a device).
    ``watch(path, reload)``, where given, registers each loaded file for hot reload
    (``sinewy run --watch``): a changed file's samples replace those of its Sound.
    Load sounds in a STARTUP system (decoding takes time and memory); ``play`` and ``stop``
    are cheap enough for UPDATE systems: ``play`` makes the voice record and nothing else.
    """

    def __init__(self, mixer: Mixer, resolve: Callable[..., Path],
                 watch: Callable[[Path, Callable[[Path], None]], None] | None = None) -> None:
        self.mixer = mixer
        self.output = "not started"
        self._resolve = resolve
        self._watch = watch  # watch(path, reload): the App's hot reload, where it watches
        self._sounds: dict[Path, Sound] = {}
        self._music_volume = 1.0

    @property
    def rate(self) -> int:
        """The mixer's sample rate (Hz): every Sound is converted to it."""
        return self.mixer.rate

    def load(self, path: PathLike, *, volume: float | None = None,
             polyphony: int | None = None) -> Sound:
        """The Sound of the WAV or OGG file ``path`` (relative paths through
        ``app.resolve_path(path, what="sound")``), decoded once per file. ``volume`` and
        ``polyphony``, where given, set the sound's defaults."""
        file = self._resolve(path, what="sound").resolve()
        sound = self._sounds.get(file)
        if sound is None:
            sound = self._sounds[file] = read_sound(file, self.rate)
            if self._watch is not None:
                self._watch(file, self._reload)
        if volume is not None:
            sound.volume = volume
        if polyphony is not None:
            sound.polyphony = polyphony
        return sound

    def _reload(self, file: Path) -> None:
        """Decode the changed ``file`` again into its Sound (the voices playing it go on)."""
        self.mixer.replace_samples(self._sounds[file], read_sound(file, self.rate))

    def from_samples(self, samples: np.ndarray, *, rate: int = DEFAULT_RATE,
                     name: str = "<samples>", volume: float = 1.0,
                     polyphony: int = DEFAULT_POLYPHONY) -> Sound:
        """A Sound of samples made in code (``sinewy.audio.synth``), ``(n,)`` mono or
        ``(n, 2)`` stereo in [-1, 1] at ``rate`` Hz."""
        return sound_from_samples(samples, rate, self.rate, name=name, volume=volume,
                                  polyphony=polyphony)

    def play(self, sound: Sound, volume: float = 1.0, pan: float = 0.0) -> Voice:
        """Start ``sound`` (``volume`` a gain times the sound's, ``pan`` in [-1, 1]); see
        ``Mixer.play`` for the polyphony rule."""
        return self.mixer.play(sound, volume, pan)

    def stop(self, target: Voice | Sound) -> None:
        """Stop a voice, or every voice of a sound."""
        self.mixer.stop(target)

    def stop_all(self) -> None:
        """Stop every effect and the music."""
        self.mixer.stop_all()

    def play_music(self, music: Sound | PathLike, *, loop: bool = True) -> Voice:
        """Play ``music`` (a Sound or a file, loaded as ``load`` does) at ``music_volume``,
        in place of the music playing; it loops seamlessly unless ``loop=False``."""
        sound = music if isinstance(music, Sound) else self.load(music)
        return self.mixer.play_music(sound, loop=loop, volume=self._music_volume)

    def stop_music(self) -> None:
        self.mixer.stop_music()

    @property
    def music(self) -> Voice | None:
        """The music voice while music plays."""
        return self.mixer.music

    @property
    def music_volume(self) -> float:
        """The music's gain: applies to the music playing and to later ``play_music``."""
        return self._music_volume

    @music_volume.setter
    def music_volume(self, value: float) -> None:
        self._music_volume = check_volume(value, "music volume")
        music = self.mixer.music
        if music is not None:
            music.volume = self._music_volume

    @property
    def master_volume(self) -> float:
        """The gain of the whole mix (before it is clipped to full scale)."""
        return self.mixer.master

    @master_volume.setter
    def master_volume(self, value: float) -> None:
        self.mixer.master = value

    def voices(self) -> list[Voice]:
        """The effect voices playing, oldest first."""
        return self.mixer.voices()
