"""Sound fuzz campaign: WAV and Ogg Vorbis files, mutated and crafted, give a Sound of finite
samples within the bounds or a one-line ``SoundFileError`` naming the file: never another
exception, a hang, or unbounded memory. A bounded part runs in every test run, the whole
under ``SINEWY_LONG=1`` (see tests/campaign.py).

Ogg mutations are checksummed again after they change a page, so that the decoder, not the
checksum, meets them."""

from __future__ import annotations

import random
import struct
import time
import tracemalloc

import numpy as np
import soundfile
from audio_inputs import RATE, ogg_file, pcm_wav, sine_pcm
from campaign import cases, seed
from sinewy.audio.sound import SoundFileError, max_frames, ogg_crc, read_sound

EXTREMES = [0, 1, 2, 3, 7, 8, 16, 24, 32, 64, 254, 255, 999, 1000, 48000, 384000, 384001,
            0x7FFF, 0xFFFF, 0x7FFFFFFF, 0xFFFFFFFF]
FMT_FIELDS = [(0, 2), (2, 2), (4, 4), (8, 4), (12, 2), (14, 2)]  # tag, channels, rate, ...
CASE_SECONDS = 10.0
CASE_BYTES = 64 << 20  # the sources decode to under 1 MB; a bound is 256 MiB


def sources(folder) -> dict[str, bytes]:
    pcm_wav(folder / "pcm.wav", np.stack([sine_pcm(440, 0.05), sine_pcm(660, 0.05)], 1))
    soundfile.write(str(folder / "float.wav"), np.linspace(-1, 1, 800), 22050, subtype="FLOAT")
    soundfile.write(str(folder / "adpcm.wav"), np.sin(np.arange(4000) / 9), 16000,
                    subtype="IMA_ADPCM")
    t = np.arange(RATE // 10) / RATE
    ogg_file(folder / "tone.ogg", np.stack([np.sin(2000 * t), np.cos(3000 * t)], 1) * 0.4)
    return {name: (folder / name).read_bytes()
            for name in ("pcm.wav", "float.wav", "adpcm.wav", "tone.ogg")}


def mutate_wav(data: bytes, rng: random.Random) -> bytes:
    out = bytearray(data)
    fmt = out.find(b"fmt ") + 8
    for _ in range(rng.randint(1, 3)):
        match rng.randrange(6):
            case 0:  # a format field to an extreme
                offset, size = rng.choice(FMT_FIELDS)
                value = rng.choice(EXTREMES) & ((1 << 8 * size) - 1)
                out[fmt + offset:fmt + offset + size] = value.to_bytes(size, "little")
            case 1:  # a chunk size to an extreme
                where = rng.choice([4, fmt - 4, out.find(b"data") + 4])
                out[where:where + 4] = rng.choice(EXTREMES).to_bytes(4, "little")
            case 2:  # an odd-sized chunk before the data
                body = bytes(rng.randrange(256) for _ in range(rng.choice([1, 3, 5])))
                at = out.find(b"data")
                out[at:at] = b"junk" + struct.pack("<I", len(body)) + body + b"\0"
            case 3:  # samples to NaN, inf or huge values (float files)
                at = out.find(b"data") + 8 + 4 * rng.randrange(100)
                out[at:at + 4] = struct.pack("<f", rng.choice([np.nan, np.inf, -np.inf, 3e38]))
            case 4:
                out = out[:rng.randrange(len(out) + 1)]
            case _:
                at = rng.randrange(len(out))
                out[at] = rng.randrange(256)
    return bytes(out)


def ogg_pages(data: bytes) -> list[bytearray]:
    pages, offset = [], 0
    while offset < len(data):
        end = offset + 27 + data[offset + 26]
        end += sum(data[offset + 27:end])
        pages.append(bytearray(data[offset:end]))
        offset = end
    return pages


def checksummed(page: bytearray) -> bytearray:
    page[22:26] = bytes(4)
    page[22:26] = ogg_crc(page).to_bytes(4, "little")
    return page


def mutate_ogg(data: bytes, rng: random.Random) -> bytes:
    pages = ogg_pages(data)
    for _ in range(rng.randint(1, 3)):
        index = rng.randrange(len(pages))
        page = pages[index]
        body = 27 + page[26]
        match rng.randrange(5):
            case 0:  # the identification header's channels or rate
                if index == 0:
                    at, size = rng.choice([(body + 11, 1), (body + 12, 4)])
                    value = rng.choice(EXTREMES) & ((1 << 8 * size) - 1)
                    page[at:at + size] = value.to_bytes(size, "little")
            case 1:  # a granule position (the stream's length) to an extreme
                page[6:14] = rng.choice([0, 1, 2**32 - 1, 2**62, 2**64 - 1]).to_bytes(8, "little")
            case 2 if len(page) > body:  # bytes of a packet
                for _ in range(rng.randint(1, 8)):
                    page[rng.randrange(body, len(page))] = rng.randrange(256)
            case 3 if len(pages) > 2:  # a page repeated
                pages.insert(index, bytearray(page))
            case _:  # the end-of-stream flag moved
                page[5] ^= 0x04
        checksummed(page)
    return b"".join(pages)


def check_case(path, data: bytes) -> str:
    path.write_bytes(data)
    tracemalloc.start()
    start = time.process_time()
    try:
        sound = read_sound(path, RATE)
        outcome = "loaded"
        assert np.isfinite(sound.channels).all() and sound.frames <= max_frames(RATE)
    except SoundFileError as error:
        message = str(error)
        assert message.startswith(f"{path}: ") and "\n" not in message, message
        outcome = "refused"
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    elapsed = time.process_time() - start
    assert elapsed < CASE_SECONDS, (path.name, elapsed)
    assert peak < CASE_BYTES, (path.name, peak)
    return outcome


def test_mutated_wav_and_ogg_files_load_or_are_refused_in_bounds(tmp_path) -> None:
    base = sources(tmp_path)
    rng = random.Random(seed(905))
    outcomes: dict[str, set[str]] = {"wav": set(), "ogg": set()}
    for k in range(cases(long=3000, bounded=160)):
        name = rng.choice(sorted(base))
        kind = name[-3:]
        data = (mutate_ogg if kind == "ogg" else mutate_wav)(base[name], rng)
        outcomes[kind].add(check_case(tmp_path / f"case{k}.{kind}", data))
        (tmp_path / f"case{k}.{kind}").unlink()
    assert outcomes == {"wav": {"loaded", "refused"}, "ogg": {"loaded", "refused"}}, outcomes


def test_the_crafted_categories_are_refused_in_bounds(tmp_path) -> None:
    """The review's attacks, each a category: 1 Hz and 4294967295 Hz files, 255 channels, a
    short fmt chunk, an hour of silence, NaN floats, a lying length."""
    from test_bounds import wav_bytes, with_vorbis_rate

    ogg = sources(tmp_path)["tone.ogg"]
    hour = tmp_path / "hour.ogg"
    with soundfile.SoundFile(str(hour), "w", 8000, 1, format="OGG", subtype="VORBIS") as out:
        for _ in range(60):
            out.write(np.zeros(8000 * 60))
    crafted = {
        "hz1.wav": wav_bytes(bytes(1000), rate=1),
        "hz1-long.wav": wav_bytes(bytes(10_000), rate=1, bits=8),
        "ch255.wav": wav_bytes(bytes(255 * 2 * 4), channels=255),
        "fmt14.wav": wav_bytes(bytes(40), fmt_size=14),
        "nan.wav": wav_bytes(struct.pack("<4f", 0.0, np.nan, np.inf, 1.0), tag=3, bits=32),
        "hz-max.ogg": with_vorbis_rate(ogg, 0xFFFFFFFF),
        "hz1.ogg": with_vorbis_rate(ogg, 1),
        "hour.ogg": hour.read_bytes(),
    }
    for name, data in crafted.items():
        assert check_case(tmp_path / name, data) == "refused", name
