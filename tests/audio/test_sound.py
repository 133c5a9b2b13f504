"""Decoding WAV and Ogg Vorbis files written by other tools, and refusing files that are missing,
foreign, truncated or corrupt with an error naming the file."""

from __future__ import annotations

import numpy as np
import pytest
import soundfile
from audio_inputs import RATE, ogg_file, pcm_wav, sine_pcm
from campaign import cases, seed
from sinewy.audio.audio import Audio
from sinewy.audio.mixer import Mixer
from sinewy.audio.sound import SoundFileError, ogg_crc, read_sound, sound_from_samples
from sinewy.core.paths import MissingFileError, find_file


def test_a_mono_wav_feeds_both_channels_exactly(tmp_path) -> None:
    pcm = sine_pcm()
    expected = pcm_wav(tmp_path / "beep.wav", pcm)
    sound = read_sound(tmp_path / "beep.wav", RATE)
    assert sound.samples.shape == (len(pcm), 2) and sound.samples.dtype == np.float32
    np.testing.assert_array_equal(sound.samples[:, 0], expected)
    np.testing.assert_array_equal(sound.samples[:, 1], expected)
    assert sound.name == str(tmp_path / "beep.wav") and sound.duration == 0.25
    assert not sound.samples.flags.writeable  # shared by every voice


def test_a_stereo_wav_keeps_its_channels(tmp_path) -> None:
    left, right = sine_pcm(440.0), sine_pcm(660.0)
    expected = pcm_wav(tmp_path / "two.wav", np.stack([left, right], axis=1))
    np.testing.assert_array_equal(read_sound(tmp_path / "two.wav", RATE).samples, expected)


def test_a_float_wav_decodes(tmp_path) -> None:
    samples = np.linspace(-0.9, 0.9, 1000, dtype=np.float32)
    soundfile.write(str(tmp_path / "ramp.wav"), samples, RATE, subtype="FLOAT")
    sound = read_sound(tmp_path / "ramp.wav", RATE)
    np.testing.assert_array_equal(sound.samples, np.stack([samples, samples], axis=1))


def test_a_wav_at_another_rate_is_resampled_to_the_mixer_rate(tmp_path) -> None:
    pcm_wav(tmp_path / "low.wav", sine_pcm(200.0, 0.5, 24000), rate=24000)
    sound = read_sound(tmp_path / "low.wav", RATE)
    assert abs(sound.frames - RATE // 2) <= 2
    t = np.arange(sound.frames) / RATE
    # miniaudio's resampler filters, which delays the sound by a few frames
    errors = [np.abs(sound.samples[100:-100, 0] - 0.5 * np.sin(2 * np.pi * 200 * (t - lag / RATE))
                     [100:-100]).max() for lag in range(6)]
    assert min(errors) < 0.005, errors


def test_an_ogg_vorbis_file_decodes_close_to_its_source(tmp_path) -> None:
    t = np.arange(RATE) / RATE
    source = 0.5 * np.sin(2 * np.pi * 330 * t) * np.sin(np.pi * t)  # a swell over a second
    stereo = np.stack([source, 0.5 * source], axis=1)
    sound = read_sound(ogg_file(tmp_path / "swell.ogg", stereo), RATE)
    assert sound.frames == RATE
    error = sound.samples - stereo
    assert np.sqrt(np.mean(error**2)) < 0.005  # lossy, but close: under -46 dB of full scale
    for channel in (0, 1):
        assert np.corrcoef(sound.samples[:, channel], stereo[:, channel])[0, 1] > 0.999


def test_sounds_made_in_code_are_converted_to_the_mixer_rate(tmp_path) -> None:
    mono = np.sin(np.arange(4800) / 7.0) * 0.5
    sound = sound_from_samples(mono, RATE, RATE, name="made")
    np.testing.assert_array_equal(sound.samples, np.stack([mono, mono], 1).astype(np.float32))
    slow = sound_from_samples(mono, 16000, RATE, name="slow")
    assert abs(slow.frames - 3 * len(mono)) <= 3
    with pytest.raises(ValueError, match="made: samples must be finite"):
        sound_from_samples(np.array([0.0, np.nan]), RATE, RATE, name="made")
    with pytest.raises(ValueError, match=r"made: samples must have shape \(n,\) or \(n, 1\|2\)"):
        sound_from_samples(np.zeros((3, 5)), RATE, RATE, name="made")
    with pytest.raises(ValueError, match="made: samples must be floats"):
        sound_from_samples(np.zeros(3, np.int16), RATE, RATE, name="made")
    with pytest.raises(ValueError, match="made: a sound needs at least one frame"):
        sound_from_samples(np.zeros(0), RATE, RATE, name="made")


def test_audio_load_resolves_relative_paths_once_per_file(tmp_path) -> None:
    (tmp_path / "sounds").mkdir()
    pcm_wav(tmp_path / "sounds" / "hit.wav", sine_pcm())
    audio = Audio(Mixer(RATE), lambda path, what: find_file(path, folder=tmp_path, what=what))
    hit = audio.load("sounds/hit.wav", volume=0.5)
    assert audio.load(tmp_path / "sounds" / "hit.wav", polyphony=2) is hit
    assert audio.load("sounds/../sounds/hit.wav") is hit
    assert (hit.volume, hit.polyphony) == (0.5, 2)
    with pytest.raises(MissingFileError) as missing:
        audio.load("sounds/miss.wav")
    assert str(missing.value) == (f"sound 'sounds/miss.wav' not found; looked for "
                                  f"{tmp_path / 'sounds' / 'miss.wav'}")


def test_missing_and_foreign_files_are_errors_naming_them(tmp_path) -> None:
    missing = tmp_path / "gone.wav"
    with pytest.raises(FileNotFoundError, match=f"{missing}: not found, expected a WAV or OGG"):
        read_sound(missing, RATE)
    with pytest.raises(SoundFileError, match=f"{tmp_path}: is a folder, expected a WAV or OGG"):
        read_sound(tmp_path, RATE)
    for name, data, says in (
        ("empty.wav", b"", "it is empty"),
        ("text.ogg", b"these are not the samples\n", "it starts with b'these are no'"),
        ("garbage.wav", bytes(range(256)) * 4, r"it starts with b'\\x00\\x01"),
        ("mp3.wav", b"ID3\x04\x00" + bytes(500), "it starts with b'ID3"),
    ):
        (tmp_path / name).write_bytes(data)
        with pytest.raises(SoundFileError, match=rf"{name}: not a WAV or OGG sound file \({says}"
                           ) as error:
            read_sound(tmp_path / name, RATE)
        assert "expected b'RIFF' ... b'WAVE' or b'OggS'" in str(error.value)


def test_truncated_and_malformed_wavs_are_refused(tmp_path) -> None:
    whole = tmp_path / "whole.wav"
    pcm_wav(whole, sine_pcm())
    data = whole.read_bytes()
    cases_ = {
        "half.wav": (data[:len(data) // 2],
                     r"truncated WAV: the 'data' chunk at offset 36 declares 24000 bytes, only "
                     rf"{len(data) // 2 - 44} follow"),
        "header.wav": (data[:30], "truncated WAV: the 'fmt ' chunk at offset 12 declares 16"),
        "nodata.wav": (data[:36], "truncated WAV: no data chunk in its 36 bytes"),
        "swapped.wav": (data[:12] + b"data" + bytes(4) + data[12:],
                        "WAV data chunk at offset 12 comes before any 'fmt ' chunk"),
    }
    for name, (content, message) in cases_.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(SoundFileError, match=f"{tmp_path / name}: {message}"):
            read_sound(tmp_path / name, RATE)
    bad_format = bytearray(data)
    bad_format[20:22] = (0x7777).to_bytes(2, "little")  # no such WAV encoding
    (tmp_path / "format.wav").write_bytes(bad_format)
    with pytest.raises(SoundFileError, match=r"format.wav: WAV encoding 0x7777 is not one "
                                              r"miniaudio reads \(expected one of: PCM, IEEE"):
        read_sound(tmp_path / "format.wav", RATE)
    no_channels = bytearray(data)
    no_channels[22:24] = bytes(2)
    (tmp_path / "mute.wav").write_bytes(no_channels)
    with pytest.raises(SoundFileError, match=r"mute\.wav: WAV 'fmt ' chunk gives 0 channels at "
                                             "48000 Hz"):
        read_sound(tmp_path / "mute.wav", RATE)
    pcm_wav(tmp_path / "none.wav", np.zeros(0))
    with pytest.raises(SoundFileError, match=r"none\.wav: the WAV file holds no audio frames"):
        read_sound(tmp_path / "none.wav", RATE)
    for bits, align in ((40, 5), (16, 4), (0, 2)):  # no such PCM layout; a layout of 2 channels
        garbled = bytearray(data)
        garbled[32:36] = align.to_bytes(2, "little") + bits.to_bytes(2, "little")
        (tmp_path / "bits.wav").write_bytes(garbled)
        with pytest.raises(SoundFileError, match=rf"bits.wav: WAV 'fmt ' chunk gives {bits} bits "
                                                 rf"per sample and {align} bytes per frame for 1 "
                                                 r"channels \(expected 8 or 16 or 24 or 32 bits"):
            read_sound(tmp_path / "bits.wav", RATE)


def test_every_cut_of_a_wav_or_ogg_file_is_refused(tmp_path) -> None:
    """A decoder returns what it could read of a truncated file: every strict prefix must be
    an error instead, never a shorter sound."""
    pcm_wav(tmp_path / "w.wav", sine_pcm(seconds=0.05))
    t = np.arange(RATE // 2) / RATE
    ogg_file(tmp_path / "o.ogg", 0.4 * np.sin(2 * np.pi * 500 * t))
    rng = np.random.default_rng(seed(902))
    for name in ("w.wav", "o.ogg"):
        data = (tmp_path / name).read_bytes()
        cut_file = tmp_path / f"cut-{name}"
        cuts = {1, 4, 12, 27, 28, len(data) - 1, *rng.integers(1, len(data), cases(400, 40)),
                *page_starts(data)[1:]}  # whole pages, but not the last one
        for cut in sorted(cuts):
            cut_file.write_bytes(data[:cut])
            with pytest.raises(SoundFileError, match=f"{cut_file}: ") as error:
                read_sound(cut_file, RATE)
            assert "truncated" in str(error.value) or "not a WAV or OGG" in str(error.value), cut


def page_starts(data: bytes) -> list[int]:
    """Where each page of an Ogg file starts (none for other files)."""
    starts, offset = [], 0
    while data[:4] == b"OggS" and offset < len(data):
        starts.append(offset)
        segments = data[offset + 26]
        offset += 27 + segments + sum(data[offset + 27:offset + 27 + segments])
    return starts


def test_corrupt_ogg_bytes_fail_the_page_checksum(tmp_path) -> None:
    t = np.arange(RATE // 4) / RATE
    data = ogg_file(tmp_path / "o.ogg", 0.4 * np.sin(2 * np.pi * 500 * t)).read_bytes()
    rng = np.random.default_rng(seed(903))
    corrupt = tmp_path / "corrupt.ogg"
    for offset in rng.integers(4, len(data), cases(300, 30)):
        changed = bytearray(data)
        changed[offset] ^= 1 << int(rng.integers(8))
        corrupt.write_bytes(changed)
        with pytest.raises(SoundFileError, match=f"{corrupt}: ") as error:
            read_sound(corrupt, RATE)
        message = str(error.value)
        assert any(what in message for what in ("checksum", "truncated", "bad Ogg page")), message


def test_the_ogg_checksum_is_the_one_libogg_writes() -> None:
    """Against a bitwise CRC-32 (polynomial 0x04C11DB7, MSB first, initial 0)."""
    def slow_crc(data: bytes) -> int:
        crc = 0
        for byte in data:
            crc ^= byte << 24
            for _ in range(8):
                crc = ((crc << 1) ^ 0x04C11DB7) if crc & 0x80000000 else crc << 1
                crc &= 0xFFFFFFFF
        return crc

    rng = np.random.default_rng(seed(904))
    for size in (0, 1, 27, 300):
        data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        assert ogg_crc(data) == slow_crc(data)


def test_an_ogg_without_vorbis_is_a_clear_error(tmp_path) -> None:
    opus = ogg_file(tmp_path / "voice.ogg", np.zeros(4800), subtype="OPUS")
    with pytest.raises(SoundFileError, match=r"voice.ogg: cannot decode this OGG file \(miniaudio"
                                              r": [^)]+\); expected Vorbis audio in the Ogg"):
        read_sound(opus, RATE)
    page = bytearray(b"OggS" + bytes(23))  # one whole, empty page that ends the stream
    page[5] = 0x04
    page[22:26] = ogg_crc(page).to_bytes(4, "little")
    (tmp_path / "empty.ogg").write_bytes(page)
    with pytest.raises(SoundFileError, match=r"empty\.ogg: cannot decode this OGG file"):
        read_sound(tmp_path / "empty.ogg", RATE)
