"""Sound files as untrusted input: lengths, rates, channels and samples are bounded and checked
before they cost memory, every refusal is one line naming the file, and no volume, however
large, sends a non-finite sample to the sink."""

from __future__ import annotations

import os
import struct
import time
import tracemalloc

import numpy as np
import pytest
import soundfile
from audio_inputs import RATE, known_sound, ogg_file
from sinewy.audio import sound as sound_module
from sinewy.audio.mixer import Mixer, VoiceState
from sinewy.audio.sink import NullSink
from sinewy.audio.sound import Sound, SoundFileError, ogg_crc, read_sound


def wav_bytes(pcm: bytes, *, channels: int = 1, rate: int = RATE, bits: int = 16, tag: int = 1,
              fmt_size: int = 16, before_data: bytes = b"", after_data: bytes = b"") -> bytes:
    """A WAV file written out by hand: 'fmt ' (cut to ``fmt_size``), extra chunks, 'data'
    (padded to an even size), more chunks."""
    align = channels * bits // 8
    byte_rate = rate * align & 0xFFFFFFFF
    fmt = struct.pack("<HHIIHH", tag, channels, rate, byte_rate, align, bits)[:fmt_size]
    body = (b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + before_data
            + b"data" + struct.pack("<I", len(pcm)) + pcm + b"\0" * (len(pcm) & 1) + after_data)
    return b"RIFF" + struct.pack("<I", len(body)) + body


def chunk(name: bytes, content: bytes) -> bytes:
    return name + struct.pack("<I", len(content)) + content + b"\0" * (len(content) & 1)


def refused(path, says: str) -> str:
    with pytest.raises(SoundFileError) as error:
        read_sound(path, RATE)
    message = str(error.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    assert says in message, message
    return message


def test_a_wav_with_odd_sized_chunks_and_their_pad_bytes_decodes_exactly(tmp_path) -> None:
    pcm = bytes(range(1, 8))  # 7 frames of 8-bit unsigned mono: an odd-sized data chunk
    data = wav_bytes(pcm, bits=8, before_data=chunk(b"LIST", b"abc"),
                     after_data=chunk(b"id3 ", b"x"))
    (tmp_path / "odd.wav").write_bytes(data)
    sound = read_sound(tmp_path / "odd.wav", RATE)
    expected = (np.frombuffer(pcm, np.uint8).astype(np.float64) - 128) / 128
    np.testing.assert_array_equal(sound.samples, np.stack([expected, expected], 1))


def test_wrong_fmt_chunks_rates_and_channels_are_named_for_what_they_are(tmp_path) -> None:
    frames = bytes(40)
    for name, data, says in (
        ("fmt14.wav", wav_bytes(frames, fmt_size=14), "WAV 'fmt ' chunk is 14 bytes long "
                                                      "(expected at least 16"),
        ("ch255.wav", wav_bytes(bytes(255 * 2 * 3), channels=255),
         "WAV 'fmt ' chunk gives 255 channels at 48000 Hz (expected 1 to 254 channels"),
        ("hz1.wav", wav_bytes(frames, rate=1), "gives 1 channels at 1 Hz (expected 1 to 254 "
                                               "channels at 1000 to 384000 Hz)"),
        ("hzmax.wav", wav_bytes(frames, rate=0xFFFFFFFF), "at 4294967295 Hz (expected"),
    ):
        (tmp_path / name).write_bytes(data)
        refused(tmp_path / name, says)
    (tmp_path / "hz1000.wav").write_bytes(wav_bytes(bytes(2000), rate=1000))
    assert read_sound(tmp_path / "hz1000.wav", RATE).frames == 48000


def with_vorbis_rate(data: bytes, rate: int) -> bytes:
    """``data`` (an Ogg Vorbis file) with the rate of its identification header replaced and
    the first page's checksum made right again."""
    page = bytearray(data)
    body = 27 + page[26]
    assert page[body:body + 7] == b"\x01vorbis"
    page[body + 12:body + 16] = rate.to_bytes(4, "little")
    end = body + sum(page[27:body])
    first = bytearray(page[:end])
    first[22:26] = bytes(4)
    page[22:26] = ogg_crc(first).to_bytes(4, "little")
    return bytes(page)


def test_an_ogg_declaring_an_impossible_rate_is_refused_not_a_silent_sound(tmp_path) -> None:
    data = ogg_file(tmp_path / "a.ogg", np.zeros(4800)).read_bytes()
    (tmp_path / "max.ogg").write_bytes(with_vorbis_rate(data, 0xFFFFFFFF))
    refused(tmp_path / "max.ogg", "Vorbis header gives 1 channels at 4294967295 Hz (expected")
    (tmp_path / "same.ogg").write_bytes(with_vorbis_rate(data, RATE))  # the rewrite itself
    assert read_sound(tmp_path / "same.ogg", RATE).frames == 4800


def test_a_sound_longer_than_the_bound_is_refused_before_it_is_decoded(tmp_path) -> None:
    seconds = sound_module.MAX_SECONDS + 1
    (tmp_path / "long.wav").write_bytes(wav_bytes(bytes(int(seconds * 1000)), rate=1000,
                                                  bits=8))
    tracemalloc.start()
    message = refused(tmp_path / "long.wav", f"declares {int(seconds * RATE)} frames, more "
                                             f"than the {int(600 * RATE)} frames a sound at "
                                             f"48000 Hz may have (at most 600 s and 256 MiB")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 8 << 20, (peak, message)  # the file is 0.6 MB; its decoding would be 230 MB
    ogg = tmp_path / "silence.ogg"
    with soundfile.SoundFile(str(ogg), "w", 8000, 1, format="OGG", subtype="VORBIS") as out:
        for _ in range(int(seconds)):  # libsndfile crashes on one long Vorbis write
            out.write(np.zeros(8000))
    assert ogg.stat().st_size < 200_000  # Vorbis silence is tiny
    refused(ogg, "the OGG file declares")


def test_decoding_stops_at_the_bound_when_the_file_lies_about_its_length(tmp_path,
                                                                         monkeypatch) -> None:
    """The declared length only sizes the first buffer: decoding itself is bounded."""
    ogg = ogg_file(tmp_path / "tone.ogg", 0.3 * np.sin(np.arange(RATE) / 5.0))
    real = sound_module.miniaudio.vorbis_get_info

    def lying(data: bytes):
        info = real(data)
        info.num_frames = 10
        return info

    monkeypatch.setattr(sound_module.miniaudio, "vorbis_get_info", lying)
    monkeypatch.setattr(sound_module, "MAX_SECONDS", 0.5)
    refused(ogg, "the OGG file decodes past its declared length, more than the 24000 frames")
    monkeypatch.setattr(sound_module, "MAX_SECONDS", 2.0)
    assert read_sound(ogg, RATE).frames == RATE  # a lie only costs a grown buffer


def test_non_finite_samples_are_refused_at_load(tmp_path) -> None:
    for name, value, subtype in (("nan.wav", np.nan, "FLOAT"), ("inf.wav", np.inf, "FLOAT"),
                                 ("big.wav", 1e300, "DOUBLE")):  # 1e300 is inf in float32
        samples = np.zeros(100)
        samples[37] = value
        soundfile.write(str(tmp_path / name), samples, RATE, subtype=subtype)
        refused(tmp_path / name, "frame 37 of the decoded WAV holds NaN or infinity")
    with pytest.raises(ValueError, match="made: samples must be finite, frame 2 holds NaN"):
        Sound(np.array([[0, 0], [0, 0], [np.nan, 0]], np.float32), RATE, name="made")


def test_volumes_whose_product_overflows_float32_never_reach_the_sink() -> None:
    """Each voice's gain is capped so that its loudest sample reaches at most 1e6."""
    blocks: list[np.ndarray] = []
    sink = NullSink(lambda block: blocks.append(block.copy()))
    mixer = Mixer(RATE)
    sink.open(mixer)
    mixer.master = 1e30
    loud = Sound(np.full((3000, 2), 3e38, np.float32), RATE, name="loud", volume=1e30)
    mixer.play(loud, volume=1e30)
    mixer.play(Sound(np.zeros((5000, 2), np.float32), RATE, name="zero"), volume=1e300)
    sink.pump(4000 / RATE)
    quiet = known_sound(5, 3000, amplitude=1e-3, volume=1e30)
    mixer.play(quiet, volume=1e30, pan=-1.0)
    sink.pump(8000 / RATE)
    out = np.concatenate(blocks)
    assert out.shape == (8000, 2) and np.isfinite(out).all()
    np.testing.assert_array_equal(out[:3000], 1.0)  # saturated, not NaN
    np.testing.assert_array_equal(out[3000:4000], 0.0)
    left = quiet.samples[:, 0].astype(np.float64) * (1e6 / np.abs(quiet.samples).max()) * 2**0.5
    np.testing.assert_allclose(out[4000:7000, 0], np.clip(left, -1, 1), atol=1e-6)
    np.testing.assert_allclose(out[4000:7000, 1], 0.0, atol=1e-6)
    np.testing.assert_array_equal(out[7000:], 0.0)


def test_bad_mixer_and_sample_rates_say_what_is_wrong() -> None:
    for rate in (float("nan"), 0, -5, 1e9, 48000.5, 500):
        with pytest.raises(ValueError, match=r"^Mixer: rate must be a whole number of Hz from "
                                             r"1000 to 384000, got "):
            Mixer(rate)
    with pytest.raises(ValueError, match="max_voices must be an int from 1 to 65536"):
        Mixer(RATE, max_voices=10**9)
    from sinewy.audio.sound import sound_from_samples
    with pytest.raises(ValueError, match="tone: rate must be a whole number of Hz"):
        sound_from_samples(np.zeros(10), 1, RATE, name="tone")
    with pytest.raises(ValueError, match="tone: 400000 frames at 1000 Hz make 153600000 at "
                                         "384000 Hz, more than the 33554432 a sound may have"):
        sound_from_samples(np.zeros(400_000, np.float32), 1000, 384000, name="tone")


def test_mixer_play_is_constant_time_in_max_voices() -> None:
    """Filling 40000 voices (each play counts a sound's voices and steals the oldest) takes
    a fraction of a second, not the minutes of a list scan per play."""
    blip = known_sound(3, 10, polyphony=40000)
    others = [known_sound(100 + k, 10) for k in range(4)]
    mixer = Mixer(RATE, max_voices=40000)
    start = time.process_time()
    first = [mixer.play(blip) for _ in range(40000)]
    thieves = [mixer.play(others[k % 4]) for k in range(30)]  # each steals the oldest of all
    assert [v.state for v in first[:31]] == [VoiceState.STOLEN] * 30 + [VoiceState.PLAYING]
    blip.polyphony = 3
    newest = mixer.play(blip)  # steals all but the two newest voices of the blip
    elapsed = time.process_time() - start
    assert elapsed < 3.0, elapsed
    assert all(v.state is VoiceState.STOLEN for v in first[:-2])
    assert mixer.voices() == [*first[-2:], *thieves, newest]
    assert all(v.playing for v in mixer.voices())


def test_a_fifo_or_an_oversized_file_is_refused_without_reading_it(tmp_path) -> None:
    os.mkfifo(tmp_path / "pipe.wav")
    start = time.monotonic()
    refused(tmp_path / "pipe.wav", "is not a regular file (a FIFO, device or socket)")
    assert time.monotonic() - start < 5
    with open(tmp_path / "huge.wav", "wb") as file:  # sparse: no disk used
        file.truncate(sound_module.MAX_FILE_BYTES + 1)
    tracemalloc.start()
    refused(tmp_path / "huge.wav", "is larger than 268435456 bytes")
    assert tracemalloc.get_traced_memory()[1] < 1 << 20
    tracemalloc.stop()
