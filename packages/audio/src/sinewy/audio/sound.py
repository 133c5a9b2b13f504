"""Sounds: samples decoded once into float32 stereo at the mixer's rate, with per-sound defaults.

Files are WAV (PCM, float, ADPCM: what miniaudio's dr_wav reads) or Ogg Vorbis (stb_vorbis),
decoded and resampled by miniaudio. Each file is checked before it is decoded (its RIFF chunks
or its Ogg pages must all be there), because a decoder given a truncated file quietly returns
the part it could read; a file that fails is a ``SoundFileError`` naming it.

Files are untrusted, so everything is bounded: a file is read only when it is a regular file
of at most ``MAX_FILE_BYTES``; its rate must be in ``RATES`` and its channels at most
``MAX_CHANNELS``; it is decoded (and resampled) block by block, stopping with an error once
it passes ``MAX_SECONDS`` or ``MAX_DECODED_BYTES`` of decoded stereo float32; and its samples
must all be finite.
"""

from __future__ import annotations

import math
import os
import zlib
from pathlib import Path

import miniaudio
import numpy as np
from sinewy.core.fileio import read_regular
from sinewy.core.paths import UserFileError

CHANNELS = 2
"""Every sound is stored and mixed in stereo (a mono file feeds both channels)."""

DEFAULT_POLYPHONY = 8
"""Voices of one sound that may play at once unless its ``polyphony`` says otherwise."""

RATES = range(1000, 384001)
"""The sample rates (Hz) of sound files, of samples made in code and of the mixer."""
MAX_CHANNELS = 254
"""The most channels a file may have (miniaudio's limit; they are mixed down to stereo)."""
MAX_SECONDS = 600.0
"""The longest sound a file may decode to."""
MAX_DECODED_BYTES = 256 << 20
"""The most memory a decoded sound may take (stereo float32 at the mixer's rate)."""
MAX_FILE_BYTES = 256 << 20
"""The largest sound file read."""

_FLOAT = miniaudio.SampleFormat.FLOAT32
_OGG_END_OF_STREAM = 0x04
_WAV_ENCODINGS = {0x0001: "PCM", 0x0003: "IEEE float", 0x0002: "MS ADPCM", 0x0011: "IMA ADPCM",
                  0x0006: "A-law", 0x0007: "mu-law", 0xFFFE: "extensible"}
_WAV_SAMPLE_BITS = {0x0001: (8, 16, 24, 32), 0x0003: (32, 64), 0xFFFE: (8, 16, 24, 32, 64)}
_BIT_REVERSED = bytes(int(f"{byte:08b}"[::-1], 2) for byte in range(256))
_DECODE_FRAMES = 1 << 16  # frames decoded per step


class SoundFileError(UserFileError):
    """A sound file that is not a whole WAV or Ogg Vorbis file; the message names the file."""


def check_volume(value: float, what: str) -> float:
    """``value`` as a float when it is a finite gain >= 0, else a ``ValueError`` naming ``what``."""
    value = float(value)
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{what} must be a finite number >= 0, got {value!r}")
    return value


def check_polyphony(value: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{what} must be an int >= 1, got {value!r}")
    return value


def check_rate(value: int, what: str) -> int:
    """``value`` when it is an int in ``RATES``, else a ``ValueError`` naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value not in RATES:
        raise ValueError(f"{what} must be a whole number of Hz from {RATES.start} to "
                         f"{RATES.stop - 1}, got {value!r}")
    return int(value)


class Sound:
    """Decoded samples at ``rate`` Hz, shared by every voice that plays it (read-only):
    ``samples`` ``(frames, 2)`` float32, a view of ``channels``, the same stored one channel
    after the other, ``(2, frames)``, for the mixer to scale each channel in one contiguous
    run. And the defaults of the sound: ``volume`` (a gain, multiplied with the voice's) and
    ``polyphony`` (how many voices of it may play at once; a new one then takes the place of
    the oldest, see ``Mixer.play``). Make one with ``Audio.load`` (a file, decoded once per
    path) or ``Audio.from_samples`` (samples made in code). Samples must be finite; ``peak``
    is the largest magnitude among them."""

    __slots__ = ("_polyphony", "_volume", "channels", "name", "peak", "rate")

    def __init__(self, samples: np.ndarray, rate: int, *, name: str = "<samples>",
                 volume: float = 1.0, polyphony: int = DEFAULT_POLYPHONY) -> None:
        if samples.dtype != np.float32 or samples.ndim != 2 or samples.shape[1] != CHANNELS:
            raise ValueError(f"{name}: samples must be float32 of shape (frames, {CHANNELS}), "
                             f"got {samples.dtype} {samples.shape}")
        if len(samples) == 0:
            raise ValueError(f"{name}: a sound needs at least one frame")
        finite = np.isfinite(samples).all(axis=1)
        if not finite.all():
            raise ValueError(f"{name}: samples must be finite, frame {int(np.argmin(finite))} "
                             f"holds NaN or infinity")
        self.channels = np.ascontiguousarray(samples.T)
        self.channels.flags.writeable = False
        self.peak = float(np.abs(self.channels).max())
        self.rate = check_rate(rate, f"{name}: rate")
        self.name = name
        self.volume = volume
        self.polyphony = polyphony

    @property
    def samples(self) -> np.ndarray:
        """``(frames, 2)``: frame by frame, left and right."""
        return self.channels.T

    @property
    def volume(self) -> float:
        return self._volume

    @volume.setter
    def volume(self, value: float) -> None:
        self._volume = check_volume(value, f"{self.name}: volume")

    @property
    def polyphony(self) -> int:
        return self._polyphony

    @polyphony.setter
    def polyphony(self, value: int) -> None:
        self._polyphony = check_polyphony(value, f"{self.name}: polyphony")

    @property
    def frames(self) -> int:
        return self.channels.shape[1]

    @property
    def duration(self) -> float:
        """Seconds."""
        return self.frames / self.rate

    def __repr__(self) -> str:
        return f"Sound({self.name!r}, {self.duration:.3f} s, volume={self.volume:g})"


def read_sound(path: str | os.PathLike[str], rate: int, **defaults: float) -> Sound:
    """The sound in the WAV or Ogg Vorbis file ``path``, decoded to stereo at ``rate`` Hz.
    ``defaults`` are the Sound's ``volume`` and ``polyphony``. Errors name the file:
    ``FileNotFoundError`` when it is not there, ``SoundFileError`` when it is not a whole WAV
    or Ogg Vorbis file within the bounds (see the module)."""
    path = Path(path)
    data = read_regular(path, MAX_FILE_BYTES, "a WAV or OGG sound file", SoundFileError)
    kind = _check_container(data, path)
    samples = _decode(data, kind, path, check_rate(rate, "the mixer rate"))
    if len(samples) == 0:
        raise SoundFileError(f"{path}: the {kind} file holds no audio frames")
    finite = np.isfinite(samples).all(axis=1)
    if not finite.all():
        raise SoundFileError(f"{path}: frame {int(np.argmin(finite))} of the decoded {kind} "
                             f"holds NaN or infinity (expected finite samples)")
    return Sound(samples, rate, name=str(path), **defaults)


def max_frames(rate: int) -> int:
    """The most frames a sound at ``rate`` Hz may have: ``MAX_SECONDS`` and
    ``MAX_DECODED_BYTES``, whichever is less."""
    return min(int(MAX_SECONDS * rate), MAX_DECODED_BYTES // (4 * CHANNELS))


def _decode(data: bytes, kind: str, path: Path, rate: int) -> np.ndarray:
    """The file's frames as float32 stereo at ``rate``, decoded step by step into one array
    that never grows past ``max_frames``."""
    limit = max_frames(rate)
    expected = "Vorbis audio in the Ogg stream" if kind == "OGG" else "a WAV encoding"
    try:
        info = (miniaudio.vorbis_get_info if kind == "OGG" else miniaudio.wav_get_info)(data)
        declared = math.ceil(info.num_frames * rate / info.sample_rate)
        if declared > limit:
            raise _too_long(path, kind, limit, rate, f"declares {declared} frames")
        samples = np.empty((min(declared + _DECODE_FRAMES, limit), CHANNELS), np.float32)
        filled = 0
        for block in miniaudio.stream_memory(data, _FLOAT, CHANNELS, rate, _DECODE_FRAMES):
            frames = len(block) // CHANNELS
            if filled + frames > len(samples):
                if filled + frames > limit:
                    raise _too_long(path, kind, limit, rate, "decodes past its declared length")
                grown = np.empty((min(2 * len(samples) + frames, limit), CHANNELS), np.float32)
                grown[:filled] = samples[:filled]
                samples = grown
            samples[filled:filled + frames] = np.frombuffer(block, np.float32).reshape(-1, 2)
            filled += frames
    except miniaudio.MiniaudioError as error:
        reason = ", result ".join(map(str, error.args))
        raise SoundFileError(f"{path}: cannot decode this {kind} file (miniaudio: {reason}); "
                             f"expected {expected} that miniaudio reads") from None
    return samples[:filled]


def _too_long(path: Path, kind: str, limit: int, rate: int, found: str) -> SoundFileError:
    return SoundFileError(f"{path}: the {kind} file {found}, more than the {limit} frames a "
                          f"sound at {rate} Hz may have (at most {MAX_SECONDS:g} s and "
                          f"{MAX_DECODED_BYTES >> 20} MiB decoded)")


def sound_from_samples(samples: np.ndarray, sample_rate: int, rate: int, *,
                       name: str = "<samples>", **defaults: float) -> Sound:
    """A Sound of ``samples`` made in code (``(n,)`` mono or ``(n, 2)`` stereo, in [-1, 1], at
    ``sample_rate`` Hz), converted to stereo at ``rate`` Hz (resampled by miniaudio when the
    rates differ)."""
    samples = np.asarray(samples)
    if samples.ndim not in (1, 2) or (samples.ndim == 2 and samples.shape[1] not in (1, 2)):
        raise ValueError(f"{name}: samples must have shape (n,) or (n, 1|2), got {samples.shape}")
    if not np.issubdtype(samples.dtype, np.floating):
        raise ValueError(f"{name}: samples must be floats in [-1, 1], got {samples.dtype}")
    if not np.isfinite(samples).all():
        raise ValueError(f"{name}: samples must be finite (found NaN or infinity)")
    sample_rate, rate = check_rate(sample_rate, f"{name}: rate"), check_rate(rate, "mixer rate")
    frames = math.ceil(len(samples) * rate / sample_rate)
    if frames > max_frames(rate):
        raise ValueError(f"{name}: {len(samples)} frames at {sample_rate} Hz make {frames} at "
                         f"{rate} Hz, more than the {max_frames(rate)} a sound may have (at "
                         f"most {MAX_SECONDS:g} s and {MAX_DECODED_BYTES >> 20} MiB)")
    channels = 1 if samples.ndim == 1 else samples.shape[1]
    source = np.ascontiguousarray(samples, dtype=np.float32).reshape(-1, channels)
    if sample_rate == rate:
        stereo = np.repeat(source, CHANNELS // channels, axis=1) if channels == 1 else source.copy()
    else:
        converted = miniaudio.convert_frames(_FLOAT, channels, sample_rate, source.tobytes(),
                                             _FLOAT, CHANNELS, rate)
        stereo = np.frombuffer(converted, dtype=np.float32).reshape(-1, CHANNELS)
    return Sound(stereo, rate, name=name, **defaults)


def _check_container(data: bytes, path: Path) -> str:
    """'WAV' or 'OGG' when ``data`` is a whole file of that kind, else a ``SoundFileError``."""
    if data[:4] == b"RIFF" and data[8:12] == b"WAVE":
        _check_wav(data, path)
        return "WAV"
    if data[:4] == b"OggS":
        _check_ogg(data, path)
        return "OGG"
    start = "it is empty" if not data else f"it starts with {data[:12]!r}"
    raise SoundFileError(f"{path}: not a WAV or OGG sound file ({start}; expected b'RIFF' "
                         f"... b'WAVE' or b'OggS')")


def _check_wav(data: bytes, path: Path) -> None:
    """Walk the RIFF chunks up to the data chunk: every chunk must be whole, 'fmt ' first."""
    offset, fmt = 12, False
    while offset + 8 <= len(data):
        chunk = data[offset:offset + 4]
        size = int.from_bytes(data[offset + 4:offset + 8], "little")
        body = offset + 8
        if body + size > len(data):
            raise SoundFileError(
                f"{path}: truncated WAV: the {chunk.decode('latin-1')!r} chunk at offset "
                f"{offset} declares {size} bytes, only {len(data) - body} follow")
        if chunk == b"data":
            if not fmt:
                raise SoundFileError(f"{path}: WAV data chunk at offset {offset} comes before "
                                     f"any 'fmt ' chunk (expected 'fmt ' first)")
            return
        if chunk == b"fmt ":
            _check_wav_format(data[body:body + size], path)
            fmt = True
        offset = body + size + (size & 1)  # chunks are padded to an even size
    raise SoundFileError(f"{path}: truncated WAV: no data chunk in its {len(data)} bytes")


def _check_wav_format(fmt: bytes, path: Path) -> None:
    if len(fmt) < 16:
        raise SoundFileError(f"{path}: WAV 'fmt ' chunk is {len(fmt)} bytes long (expected at "
                             f"least 16: encoding, channels, rate, byte rate, frame size, bits)")
    tag = int.from_bytes(fmt[0:2], "little")
    channels = int.from_bytes(fmt[2:4], "little")
    rate = int.from_bytes(fmt[4:8], "little")
    if tag not in _WAV_ENCODINGS:
        raise SoundFileError(f"{path}: WAV encoding {tag:#06x} is not one miniaudio reads "
                             f"(expected one of: {', '.join(_WAV_ENCODINGS.values())})")
    _check_layout(path, "WAV 'fmt ' chunk", channels, rate)
    block_align = int.from_bytes(fmt[12:14], "little")
    bits = int.from_bytes(fmt[14:16], "little")
    sizes = _WAV_SAMPLE_BITS.get(tag)
    if sizes and (bits not in sizes or block_align != channels * bits // 8):
        raise SoundFileError(
            f"{path}: WAV 'fmt ' chunk gives {bits} bits per sample and {block_align} bytes "
            f"per frame for {channels} channels (expected {' or '.join(map(str, sizes))} bits "
            f"and channels * bits / 8 bytes)")


def _check_layout(path: Path, where: str, channels: int, rate: int) -> None:
    if not 1 <= channels <= MAX_CHANNELS or rate not in RATES:
        raise SoundFileError(f"{path}: {where} gives {channels} channels at {rate} Hz "
                             f"(expected 1 to {MAX_CHANNELS} channels at {RATES.start} to "
                             f"{RATES.stop - 1} Hz)")


def _check_vorbis_header(data: bytes, path: Path) -> None:
    """The first packet of an Ogg Vorbis stream: its channels and rate (the pages are whole)."""
    body = 27 + data[26]
    header = data[body:body + 16]
    if header[:7] != b"\x01vorbis" or len(header) < 16:
        return  # not Vorbis: miniaudio's error says so
    _check_layout(path, "Vorbis header", header[11], int.from_bytes(header[12:16], "little"))


def _check_ogg(data: bytes, path: Path) -> None:
    """Walk the Ogg pages: each must be whole with its checksum right, and the last one must
    end the stream."""
    offset, flags = 0, 0
    while offset < len(data):
        if data[offset:offset + 4] != b"OggS":
            raise SoundFileError(f"{path}: bad Ogg page at offset {offset}: starts with "
                                 f"{data[offset:offset + 4]!r}, expected b'OggS'")
        header_end = offset + 27
        table_end = header_end + data[offset + 26] if header_end <= len(data) else header_end
        end = table_end + sum(data[header_end:table_end])  # the segment table: body sizes
        if end > len(data):
            raise SoundFileError(f"{path}: truncated Ogg: the page at offset {offset} ends "
                                 f"past the end of the file ({len(data)} bytes)")
        page = bytearray(data[offset:end])
        page[22:26] = bytes(4)  # the checksum is over the page with its own field zeroed
        if ogg_crc(page) != int.from_bytes(data[offset + 22:offset + 26], "little"):
            raise SoundFileError(f"{path}: corrupt Ogg: the checksum of the page at offset "
                                 f"{offset} does not match its bytes")
        flags, offset = data[offset + 5], end
    if not flags & _OGG_END_OF_STREAM:
        raise SoundFileError(f"{path}: truncated Ogg: its last page does not end the stream "
                             f"(the file stops after {len(data)} bytes)")
    _check_vorbis_header(data, path)


def ogg_crc(page: bytes | bytearray) -> int:
    """The Ogg page checksum: CRC-32 with polynomial 0x04C11DB7, not reflected, initial value
    and final xor 0. zlib's CRC-32 is the reflected form of the same polynomial, so it gives
    this one over bit-reversed bytes, bit-reversed back (and zlib's initial and final
    inversion undone)."""
    reflected = zlib.crc32(bytes(page).translate(_BIT_REVERSED), 0xFFFFFFFF) ^ 0xFFFFFFFF
    return int(f"{reflected:032b}"[::-1], 2)
