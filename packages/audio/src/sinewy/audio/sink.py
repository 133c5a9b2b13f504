"""Where the mix goes: miniaudio's playback device, or a null sink that keeps time without one.

Both pull blocks from the ``Mixer``: the device from its own thread whenever it needs frames,
the null sink once per App frame (``pump``), as many frames as the App's clock has advanced,
so that voices start, end and are stolen as they would with a device, and a headless run
(fixed clock) mixes the same samples every time.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable, Generator, Iterator, Sequence
from contextlib import contextmanager
from typing import IO

import miniaudio
import numpy as np
from sinewy.audio.mixer import BLOCK, Mixer
from sinewy.audio.sound import CHANNELS
from sinewy.core.errors import SinewyError


class AudioDeviceError(SinewyError, RuntimeError):
    """No playback device could be opened (the plugin then uses a ``NullSink``)."""


class NullSink:
    """No device: mixes the frames the App's clock has advanced (at most one second per App
    frame: a longer stall skips the rest) and hands each block, a view valid during the call,
    to ``listener`` (for tests and recordings), or drops it."""

    name = "null"

    def __init__(self, listener: Callable[[np.ndarray], None] | None = None) -> None:
        self.listener = listener
        self._mixer: Mixer | None = None
        self._buffer = np.zeros((BLOCK, CHANNELS), np.float32)
        self._mixed = 0

    def open(self, mixer: Mixer) -> None:
        self._mixer, self._mixed = mixer, 0

    def pump(self, elapsed: float) -> None:
        """Mix up to ``elapsed`` seconds since startup."""
        mixer = self._mixer
        if mixer is None:
            raise RuntimeError("NullSink.pump: the sink is not open")
        due = round(elapsed * mixer.rate)
        self._mixed = max(self._mixed, due - mixer.rate)
        while self._mixed < due:
            block = self._buffer[:min(BLOCK, due - self._mixed)]
            mixer.mix(block)
            self._mixed += len(block)
            if self.listener is not None:
                self.listener(block)

    def close(self) -> None:
        self._mixer = None


class DeviceSink:
    """miniaudio's default playback device (or the first of ``backends`` that opens), in
    float32 stereo at the mixer's rate, with a period of ``buffer_ms``; its thread calls the
    mixer. A failure to mix on that thread plays silence and is raised in the App's thread at
    its next ``pump``."""

    def __init__(self, *, buffer_ms: int = 20,
                 backends: Sequence[miniaudio.Backend] | None = None) -> None:
        self.buffer_ms = buffer_ms
        self.backends = list(backends) if backends else None
        self.name = "device"
        self.error: BaseException | None = None
        self._device: miniaudio.PlaybackDevice | None = None

    def open(self, mixer: Mixer) -> None:
        """Open and start the device; ``AudioDeviceError`` when there is none."""
        with tempfile.TemporaryFile() as chatter:
            with _stderr_to(chatter):  # ALSA prints pages while probing: shown if it opens
                try:
                    device = miniaudio.PlaybackDevice(
                        miniaudio.SampleFormat.FLOAT32, CHANNELS, mixer.rate, self.buffer_ms,
                        backends=self.backends, app_name="sinewy")
                except miniaudio.MiniaudioError as error:
                    raise AudioDeviceError(
                        f"miniaudio could not open a playback device (result {error.args[-1]})"
                    ) from None
            chatter.seek(0)
            sys.stderr.write(chatter.read().decode(errors="replace"))  # no failure: show it
        if device.backend == "Null" and miniaudio.Backend.NULL not in (self.backends or ()):
            device.close()
            raise AudioDeviceError("miniaudio found only its null backend")
        self.name, self._device, self.error = device.backend, device, None
        stream = self._stream(mixer)
        next(stream)
        device.start(stream)

    def pump(self, elapsed: float) -> None:
        error, self.error = self.error, None
        if error is not None:
            raise RuntimeError(f"audio: mixing failed on the {self.name} device thread: "
                               f"{error!r}") from error

    def close(self) -> None:
        device, self._device = self._device, None
        if device is not None:
            device.close()

    def _stream(self, mixer: Mixer) -> Generator[memoryview | bytes, int, None]:
        """The generator miniaudio sends the frame count it needs and takes the frames from."""
        buffer = np.zeros((BLOCK, CHANNELS), np.float32)
        frames = yield b""
        while True:
            if frames > len(buffer):
                buffer = np.zeros((frames, CHANNELS), np.float32)
            out = buffer[:frames]
            try:
                mixer.mix(out)
            except Exception as error:  # never raise into miniaudio: it would stop the device
                self.error = self.error or error
                out.fill(0.0)
            frames = yield memoryview(out.reshape(-1)).cast("B")


@contextmanager
def _stderr_to(file: IO[bytes]) -> Iterator[None]:
    """File descriptor 2 (where C libraries write) goes to ``file`` within the block."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        os.dup2(file.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
