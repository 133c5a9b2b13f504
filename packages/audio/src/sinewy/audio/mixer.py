"""The mixer: the playing voices summed into a stereo float32 buffer, by numpy, block by block.

The mix of a block of frames is::

    out = clip(master * sum over voices(sound.volume * voice.volume * pan_gains(voice.pan)
                                        * samples of the voice for these frames), -1, 1)

- Pan law: constant power, normalised to unity at the centre (``pan_gains``): pan 0 plays the
  sound as it is, and ``left**2 + right**2 == 2`` at every pan, so moving a sound across
  keeps its loudness; a hard pan puts all of its power (+3 dB) on one side.
- Clipping: the sum is hard-clipped to [-1, 1] after the master volume (no limiter: keep the
  volumes such that the loud moments of a game do not add up past full scale).
- Stealing: a sound plays at most ``sound.polyphony`` voices at once and the mixer at most
  ``max_voices`` effect voices; a new voice past either limit stops the oldest voice (the one
  started first) of that sound, or else of the whole mixer, which ends as ``STOLEN``.
- Music is one more voice, apart from the effects (it is never stolen), looping seamlessly:
  the frame after the last one is the first one, within the same block.
- Gains: a voice's gain (``master * sound.volume * voice.volume``) is capped at
  ``LOUDEST / sound.peak``, so that no voice goes past a million times full scale and no product
  of finite volumes overflows float32 (the mix is clipped to full scale anyway).
- Volume, pan and stops take effect at the start of the next block (a stop cuts the voice
  there; no fade).

Threads: the mixing runs on miniaudio's device thread while the game plays and stops sounds
from its own. One lock guards the voice list and the music slot: ``play``, ``stop`` and
``play_music`` hold it for a few list operations, ``mix`` for one block. Volumes and pans
(of voices, sounds, the master) are single attribute writes (atomic in Python) that the mixer
reads once per block; a voice's ``state`` and ``position`` are written only under the lock.
"""

from __future__ import annotations

import enum
import math
import threading

import numpy as np
from sinewy.audio.sound import CHANNELS, Sound, check_rate, check_volume

DEFAULT_RATE = 48000
DEFAULT_MAX_VOICES = 32
MAX_VOICES = 1 << 16
"""The most effect voices a mixer may play at once (``max_voices``)."""
LOUDEST = 1e6
"""The largest magnitude a voice's samples may reach after its gain."""
BLOCK = 2048
"""Frames mixed per step: longer requests are mixed in blocks of this size (the scratch
buffers are this long, allocated once)."""


def pan_gains(pan: float) -> tuple[float, float]:
    """The (left, right) gains of ``pan`` in [-1 (left), 1 (right)]: constant power, unity at
    the centre: ``theta = (pan + 1) * pi / 4``, ``left = sqrt(2) cos theta``, ``right =
    sqrt(2) sin theta``."""
    theta = (pan + 1.0) * (math.pi / 4.0)
    return math.sqrt(2.0) * math.cos(theta), math.sqrt(2.0) * math.sin(theta)


def check_pan(value: float) -> float:
    value = float(value)
    if not -1.0 <= value <= 1.0:  # also refuses NaN
        raise ValueError(f"pan must be in [-1, 1] (left to right), got {value!r}")
    return value


class VoiceState(enum.Enum):
    PLAYING = "playing"
    FINISHED = "finished"
    """Played to its end."""
    STOPPED = "stopped"
    """Stopped by ``stop``, ``stop_music`` or a new ``play_music``."""
    STOLEN = "stolen"
    """Stopped to make room for a newer voice (polyphony or ``max_voices``)."""


class Voice:
    """One playing of a sound: the handle ``play`` gives. ``volume`` and ``pan`` may be
    changed while it plays; ``state``, ``playing`` and ``position`` (the next frame it plays)
    follow the mixer."""

    __slots__ = ("_pan", "_volume", "loop", "position", "sound", "state")

    def __init__(self, sound: Sound, volume: float, pan: float, loop: bool) -> None:
        self.sound = sound
        self.volume = volume
        self.pan = pan
        self.loop = loop
        self.position = 0
        self.state = VoiceState.PLAYING

    @property
    def volume(self) -> float:
        return self._volume

    @volume.setter
    def volume(self, value: float) -> None:
        self._volume = check_volume(value, "volume")

    @property
    def pan(self) -> float:
        return self._pan

    @pan.setter
    def pan(self, value: float) -> None:
        self._pan = check_pan(value)

    @property
    def playing(self) -> bool:
        return self.state is VoiceState.PLAYING

    def __repr__(self) -> str:
        return f"Voice({self.sound.name!r}, {self.state.value}, frame {self.position})"


class Mixer:
    """The voices playing at ``rate`` Hz, mixed on request into a caller's buffer (``mix``)."""

    def __init__(self, rate: int = DEFAULT_RATE, *, max_voices: int = DEFAULT_MAX_VOICES) -> None:
        self.rate = check_rate(rate, "Mixer: rate")
        if (isinstance(max_voices, bool) or not isinstance(max_voices, int)
                or not 1 <= max_voices <= MAX_VOICES):
            raise ValueError(f"Mixer: max_voices must be an int from 1 to {MAX_VOICES}, got "
                             f"{max_voices!r}")
        self.max_voices = max_voices
        self._lock = threading.Lock()
        # effects, oldest first, in insertion-ordered dicts: all of them, and each sound's
        self._voices: dict[Voice, None] = {}
        self._of_sound: dict[Sound, dict[Voice, None]] = {}
        self._music: Voice | None = None
        self._master = 1.0
        self._sum = np.empty((CHANNELS, BLOCK), np.float32)  # one channel after the other
        self._scratch = np.empty((CHANNELS, BLOCK), np.float32)
        self._gains = np.empty((CHANNELS, 1), np.float32)

    @property
    def master(self) -> float:
        """The master volume, a gain applied to the whole mix before clipping."""
        return self._master

    @master.setter
    def master(self, value: float) -> None:
        self._master = check_volume(value, "master volume")

    def play(self, sound: Sound, volume: float = 1.0, pan: float = 0.0) -> Voice:
        """Start ``sound`` at the next block; past its ``polyphony`` the oldest voice of it is
        stolen, else past ``max_voices`` the oldest voice of all."""
        self._check_rate(sound)
        voice = Voice(sound, volume, pan, False)
        with self._lock:
            same = self._of_sound.setdefault(sound, {})
            while len(same) >= sound.polyphony:  # the oldest of the sound make room
                self._end(next(iter(same)), VoiceState.STOLEN)
            if len(self._voices) >= self.max_voices:
                self._end(next(iter(self._voices)), VoiceState.STOLEN)
            self._voices[voice] = None
            self._of_sound.setdefault(sound, {})[voice] = None
        return voice

    def play_music(self, sound: Sound, *, loop: bool = True, volume: float = 1.0) -> Voice:
        """Play ``sound`` as the music (looping by default), in place of the music playing."""
        self._check_rate(sound)
        voice = Voice(sound, volume, 0.0, loop)
        with self._lock:
            if self._music is not None:
                self._music.state = VoiceState.STOPPED
            self._music = voice
        return voice

    @property
    def music(self) -> Voice | None:
        """The music voice while it plays."""
        music = self._music
        return music if music is not None and music.playing else None

    def stop(self, target: Voice | Sound) -> None:
        """Stop one voice, or every voice of a sound (the music too when it is that sound).
        A voice that already ended is left as it is."""
        with self._lock:
            if isinstance(target, Voice):
                if target.playing:
                    self._end(target, VoiceState.STOPPED)
                return
            for voice in list(self._of_sound.get(target, ())):
                self._end(voice, VoiceState.STOPPED)
            if self._music is not None and self._music.sound is target:
                self._end(self._music, VoiceState.STOPPED)

    def replace_samples(self, sound: Sound, fresh: Sound) -> None:
        """Give ``sound`` the samples of ``fresh`` (its file reloaded) between two blocks; its
        voices go on from where they were (a voice past the new end ends, or loops)."""
        self._check_rate(fresh)
        with self._lock:
            sound.channels, sound.peak = fresh.channels, fresh.peak
            music = [] if self._music is None else [self._music]
            for voice in [*self._of_sound.get(sound, ()), *music]:
                if voice.sound is sound:
                    voice.position = min(voice.position, sound.frames)

    def stop_music(self) -> None:
        with self._lock:
            if self._music is not None:
                self._end(self._music, VoiceState.STOPPED)

    def stop_all(self) -> None:
        """Stop every effect and the music."""
        with self._lock:
            for voice in self._voices:
                voice.state = VoiceState.STOPPED
            self._voices.clear()
            self._of_sound.clear()
            if self._music is not None:
                self._end(self._music, VoiceState.STOPPED)

    def voices(self) -> list[Voice]:
        """The effect voices playing, oldest first (a copy)."""
        with self._lock:
            return list(self._voices)

    def mix(self, out: np.ndarray) -> None:
        """Fill ``out`` (float32, ``(frames, 2)``, C-contiguous) with the next ``frames`` of
        the mix, and move the voices on by as much."""
        if out.dtype != np.float32 or out.ndim != 2 or out.shape[1] != CHANNELS:
            raise ValueError(f"Mixer.mix: out must be float32 (frames, {CHANNELS}), "
                             f"got {out.dtype} {out.shape}")
        with self._lock:
            for start in range(0, len(out), BLOCK):
                self._mix_block(out[start:start + BLOCK])

    # under the lock ---------------------------------------------------------------------

    def _end(self, voice: Voice, state: VoiceState) -> None:
        voice.state = state
        if voice is self._music:
            self._music = None
            return
        del self._voices[voice]
        same = self._of_sound[voice.sound]
        del same[voice]
        if not same:
            del self._of_sound[voice.sound]

    def _mix_block(self, out: np.ndarray) -> None:
        mixed = self._sum[:, :len(out)]
        mixed.fill(0.0)
        ended = [voice for voice in self._voices if not self._add(voice, mixed)]
        for voice in ended:
            self._end(voice, VoiceState.FINISHED)
        music = self._music
        if music is not None and not self._add(music, mixed):
            self._end(music, VoiceState.FINISHED)
        np.clip(mixed, -1.0, 1.0, out=mixed)
        np.copyto(out, mixed.T)  # frame by frame, as devices take it

    def _add(self, voice: Voice, mixed: np.ndarray) -> bool:
        """Add the voice's next frames into ``mixed``; False when it reached its end."""
        left, right = pan_gains(voice.pan)
        sound = voice.sound
        gain = self._master * sound.volume * voice.volume  # float64: may be inf, never NaN
        gain = min(gain, LOUDEST / sound.peak) if sound.peak > 0.0 else 0.0
        gains = self._gains
        gains[0, 0], gains[1, 0] = gain * left, gain * right
        data = voice.sound.channels
        length, position, written, frames = data.shape[1], voice.position, 0, mixed.shape[1]
        while written < frames:
            take = min(frames - written, length - position)
            part = self._scratch[:, :take]
            np.multiply(data[:, position:position + take], gains, out=part)
            target = mixed[:, written:written + take]
            np.add(target, part, out=target)
            written += take
            position += take
            if position == length:
                if not voice.loop:
                    voice.position = position
                    return False
                position = 0
        voice.position = position
        return True

    def _check_rate(self, sound: Sound) -> None:
        if sound.rate != self.rate:
            raise ValueError(f"{sound.name}: the sound is at {sound.rate} Hz and the mixer at "
                             f"{self.rate} Hz; make it with this App's Audio.load or "
                             f"Audio.from_samples")
