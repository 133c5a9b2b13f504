"""Fuzzing of the font and image loaders: every case either loads or raises ``FontError`` /
``TextureError`` naming its file; nothing else escapes (not even a warning), nothing crashes or
hangs, and memory stays bounded.

Random mutations (bit flips, truncation, overwritten bytes) of a TrueType font, a WOFF, BMFont
text, XML and binary descriptors and their PNG pages, and PNG images; and every crafted
category of issue 16: a glyph far larger than its em or drawn far from its pen, GPOS kerning
bombs (shared pair sets, zero-sized class records), a WOFF that inflates past the bound, BMFont
files with hundreds of pages, unused bomb pages, pages outside the font's folder, a FIFO page,
400-digit numbers, NUL page names, and image headers stating billions of pixels or another
size than their record.

The campaign runs in a child process (``python test_fonts_fuzz.py CONFIG``) under an
address-space limit, so that a crash fails the test naming its case, a hang is stopped by the
timeout naming the case it stopped at, and the peak memory is measured from a clean start: the
child's peak RSS may grow by at most 192 MiB, and no case may take more than 5 s of CPU.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback
import warnings
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

RSS_GROWTH = 192 << 20
FEATURES = ("@tall = [H T];\n@round = [o g];\n"
            "feature kern {\n pos A V -100;\n pos @tall @round -200;\n} kern;\n")
CASE_SECONDS = 5.0


# ---------------------------------------------------------------- the files


def bases(folder: Path) -> dict[str, bytes]:
    """The unmutated files: fonts, descriptors and images every mutation starts from."""
    import font_bombs
    from fontmaker import binary_fnt, make_font, text_fnt, write_pages, xml_fnt

    write_pages(folder)
    ttf = make_font(folder / "base.ttf", features=FEATURES, kern_table={("A", "V"): -50})
    woff = font_bombs.font(folder / "base.woff", flavor="woff")
    page = (folder / "page 0.png").read_bytes()
    return {"ttf": ttf.read_bytes(), "woff": woff.read_bytes(), "fnt_text": text_fnt().encode(),
            "fnt_xml": xml_fnt().encode(), "fnt_binary": binary_fnt(), "png": page}


def bit_flips(data: bytearray, rng: np.random.Generator) -> bytearray:
    for _ in range(rng.integers(1, 9)):
        i = rng.integers(len(data))
        data[i] ^= 1 << int(rng.integers(8))
    return data


def truncate(data: bytearray, rng: np.random.Generator) -> bytearray:
    return data[:rng.integers(0, len(data))]


def overwrite(data: bytearray, rng: np.random.Generator) -> bytearray:
    at = int(rng.integers(len(data)))
    value = rng.choice([0, 0xFF, 0x7F, 0x80])
    data[at:at + int(rng.integers(1, 9))] = bytes([int(value)]) * int(rng.integers(1, 9))
    return data


def digits(data: bytearray, rng: np.random.Generator) -> bytearray:
    """A number of a text descriptor replaced by hundreds of digits, or a NUL put in."""
    text = bytes(data)
    spots = [i + 1 + (text[i + 1:i + 2] == b'"') for i in range(len(text) - 2)
             if text[i:i + 1] == b"=" and text[i + 1 + (text[i + 1:i + 2] == b'"')
                                               :i + 2 + (text[i + 1:i + 2] == b'"')].isdigit()]
    if not spots:
        return data
    at = int(rng.choice(spots))
    return bytearray(text[:at] + (b"9" * int(rng.integers(11, 500)) if rng.random() < 0.8
                                  else b"\0") + text[at:])


MUTATIONS: list[Callable[[bytearray, np.random.Generator], bytearray]] = [
    bit_flips, truncate, overwrite]


# ---------------------------------------------------------------- crafted attacks


def crafted(name: str, folder: Path, rng: np.random.Generator) -> tuple[str, bytes]:
    """(kind of loader, file bytes) of one crafted attack; some also write files beside."""
    import crafted_images
    import font_bombs
    from fontmaker import text_fnt

    if name == "huge_glyph":
        far = rng.random() < 0.5  # or a small glyph far from its pen
        path = font_bombs.font(folder / "a.ttf", upem=16, side=16 if far else int(
            rng.integers(2000, 32000)), at=int(rng.integers(1000, 30000)) if far else 0)
        return "ttf", path.read_bytes()
    if name == "kern_bomb":
        sub = font_bombs.shared_pair_sets() if rng.random() < 0.5 else \
            font_bombs.empty_class_records(int(rng.integers(256, 65536)))
        data = bytearray(font_bombs.gpos(sub))
        if rng.random() < 0.5:  # and damaged
            data = bit_flips(data, rng)
        path = font_bombs.font(folder / "k.ttf", gpos=bytes(data))
        return "ttf", path.read_bytes()
    if name == "woff_bomb":
        path = font_bombs.woff_bomb(folder / "b.woff", (64 << 20) + int(rng.integers(1, 64)
                                                                         << 20))
        return "ttf", path.read_bytes()
    if name == "many_pages":
        count = int(rng.integers(257, 3000))
        return "fnt", (text_fnt() + "".join(f'page id={i} file="page 0.png"\n'
                                            for i in range(2, count))).encode()
    if name == "unused_bomb_page":
        (folder / "bomb.png").write_bytes(crafted_images.png(8192, 8192, rows=0))
        return "fnt", text_fnt().replace('page id=1 file="page 1.png"',
                                         'page id=1 file="page 1.png"\npage id=7 file="bomb.png"'
                                         ).encode()
    if name == "outside_page":
        outside = str(rng.choice(["../page 0.png", "..\\page 0.png", "/etc/hostname",
                                  "C:\\x.png", "sub/../../page 0.png", ""]))
        return "fnt", text_fnt().replace('"page 0.png"', f'"{outside}"').encode()
    if name == "fifo_page":
        fifo = folder / "fifo.png"
        if not fifo.exists():
            os.mkfifo(fifo)
        return "fnt", text_fnt().replace('"page 0.png"', '"fifo.png"').encode()
    if name == "page_bomb":
        (folder / "big.png").write_bytes(crafted_images.png(
            int(rng.choice([8192, 100_000, 2**31 - 1])), 8193, rows=0))
        return "fnt", text_fnt().replace('"page 0.png"', '"big.png"').encode()
    if name == "huge_numbers":
        return "fnt", bytes(digits(bytearray(text_fnt().encode()), rng))
    if name == "image_bomb":
        side = int(rng.choice([8193, 65535, 1 << 20, 2**31 - 1]))  # 8193: all its rows
        return "png", crafted_images.png(side, side, rows=side if side == 8193 else 0)
    if name == "record_mismatch":
        return "png_record", crafted_images.png(int(rng.integers(1, 64)),
                                                int(rng.integers(1, 64)))
    raise ValueError(name)


ATTACKS = ("huge_glyph", "kern_bomb", "woff_bomb", "many_pages", "unused_bomb_page",
           "outside_page", "fifo_page", "page_bomb", "huge_numbers", "image_bomb",
           "record_mismatch")


# ---------------------------------------------------------------- one case


def run_case(folder: Path, kind: str, data: bytes) -> str:
    """Load ``data`` with its loader: "loaded" or "refused"; anything else escaping raises."""
    from sinewy.fonts import Font, FontError
    from sinewy.render.material import Texture, TextureError

    suffix = {"ttf": ".ttf", "fnt": ".fnt", "png": ".png", "png_record": ".png"}[kind]
    path = folder / f"case{suffix}"
    path.unlink(missing_ok=True)
    path.write_bytes(data)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            if kind == "ttf":
                Font.from_truetype(path, 16)
            elif kind == "fnt":
                Font.from_bmfont(path)
            elif kind == "png":
                Texture.from_file(path)
            else:
                Texture.from_encoded(data, name=str(path), expected=(64, 64))
        except (FontError, TextureError) as error:
            message = str(error)
            if str(path) not in message or "\n" in message:
                raise AssertionError(f"not one line naming the file: {message!r}") from None
            return "refused"
    return "loaded"


KIND_OF = {"ttf": "ttf", "woff": "ttf", "fnt_text": "fnt", "fnt_xml": "fnt",
           "fnt_binary": "fnt", "png": "png"}


def campaign(folder: Path, random_cases: int, attack_cases: int, seed: int) -> dict:
    files = bases(folder)
    rng = np.random.default_rng(seed)
    plan = [(f"random:{base}", base, None) for base in files for _ in range(random_cases)]
    plan += [(f"digits:{base}", base, None) for base in ("fnt_text", "fnt_xml")
             for _ in range(random_cases // 4)]
    plan += [(attack, None, attack) for attack in ATTACKS for _ in range(attack_cases)]
    counts: dict[str, dict[str, int]] = {}
    failures: list[str] = []
    slowest = [0.0, ""]
    for case, (label, base, attack) in enumerate(plan):
        print(case, label, flush=True)  # the parent names the case a crash or hang stopped at
        if attack is None:
            mutate = digits if label.startswith("digits") else MUTATIONS[case % len(MUTATIONS)]
            kind, data = KIND_OF[base], bytes(mutate(bytearray(files[base]), rng))
        else:
            kind, data = crafted(attack, folder, rng)
        start = time.process_time()
        try:
            outcome = run_case(folder, kind, data)
            seconds = time.process_time() - start
            if seconds > CASE_SECONDS:
                raise AssertionError(f"took {seconds:.1f} s of CPU")
            slowest = max(slowest, [seconds, label])
        except Exception as error:  # every escape is a failure to report
            where = traceback.extract_tb(error.__traceback__)[-1]
            failures.append(f"case {case} ({label}, crc32 {zlib.crc32(data):#010x}): "
                            f"{type(error).__name__}: {error} ({Path(where.filename).name}:"
                            f"{where.lineno})")
            outcome = "failed"
        counts.setdefault(label, {}).setdefault(outcome, 0)
        counts[label][outcome] += 1
    return {"counts": counts, "failures": failures[:20], "failed": len(failures),
            "slowest": slowest}


def run_campaign(random_cases: int, attack_cases: int, seed: int, timeout: float) -> dict:
    from campaign import run_child

    return run_child(__file__, {"random": random_cases, "attacks": attack_cases, "seed": seed},
                     timeout, RSS_GROWTH)


# ---------------------------------------------------------------- the tests


def test_a_blank_glyph_larger_than_the_inked_cell_is_packed() -> None:
    """Found by the campaign: a BMFont glyph with no ink, larger than the cell the inked glyphs
    make, crashed the packing (a broadcast error)."""
    from sinewy.fonts import Font, GlyphImage

    font = Font("blank", [GlyphImage(65, np.full((2, 2), 255, np.uint8)),
                          GlyphImage(66, np.zeros((40, 40, 4), np.uint8), 0, 40, 3.0)],
                ascent=2, descent=0, line_height=3)
    assert font.cell == (4, 4) and not font.ink[1]


def test_fonts_and_images_fuzz_campaign_in_a_child_process() -> None:
    """Every crafted category and random mutations of every base: 0 escapes, 0 crashes, 0
    hangs, bounded memory; crafted bombs refused, the unmutated-like cases loading."""
    from campaign import cases, seed

    result = run_campaign(cases(400, 24), cases(40, 3), seed=seed(16), timeout=cases(3600, 400))
    counts = result["counts"]
    for attack in ("huge_glyph", "woff_bomb", "many_pages", "outside_page", "fifo_page",
                   "page_bomb", "image_bomb", "record_mismatch"):
        assert set(counts[attack]) == {"refused"}, (attack, counts[attack])
    assert set(counts["unused_bomb_page"]) == {"loaded"}, counts["unused_bomb_page"]
    assert any("loaded" in c for label, c in counts.items() if label.startswith("random")), counts


if __name__ == "__main__":
    sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parent.parent)]
    from campaign import serve

    serve(json.loads(sys.argv[1]), address_space=2 << 30, warm=bases,
          run=lambda folder, c: campaign(folder, c["random"], c["attacks"], c["seed"]))
