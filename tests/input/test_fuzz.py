"""Mutation fuzz of input files and action maps: bad bytes give the module's error, never a crash.

CI runs a few hundred cases; ``SINEWY_LONG=1`` runs the long campaign (marked slow).
"""

from __future__ import annotations

import os
import random

import pytest
from sinewy.input.actions import ActionMapError, load_action_map
from sinewy.input.events import CursorMove, Press, Release, Scroll, Text
from sinewy.input.recording import InputFileError, InputLog, read_input_file, write_input_file

LONG = os.environ.get("SINEWY_LONG") == "1"
slow = pytest.mark.skipif(not LONG, reason="long fuzz campaign: set SINEWY_LONG=1")

EVENTS = [
    (0, CursorMove(1.5, 2.25)),
    (1, Press("space")),
    (2, Scroll(0.0, -1.0)),
    (3, Text("ok")),
    (4, Release("space")),
]
TOKENS = [b"{", b"}", b"[", b"]", b",", b":", b'"', b"\n", b"-1", b"1e999", b"NaN", b"null",
          b"true", b'"dt"', b'"frame"', b'"press"', b'"version"', b"\xff", b"\\ud800", b"0"]


def mutate(data: bytes, rng: random.Random) -> bytes:
    out = bytearray(data)
    for _ in range(rng.randint(1, 3)):
        where = rng.randrange(len(out) + 1)
        match rng.randrange(4):
            case 0 if out:
                del out[where : where + rng.randint(1, 8)]
            case 1:
                out[where:where] = rng.choice(TOKENS)
            case 2 if out:
                out[where % len(out)] = rng.randrange(256)
            case _:
                out[where:where] = out[rng.randrange(len(out) + 1):][:8]
    return bytes(out)


def fuzz_input_files(tmp_path, cases: int, seed: int) -> None:
    valid = tmp_path / "valid.jsonl"
    write_input_file(valid, InputLog(EVENTS, frames=5, fixed_dt=1 / 60, frame_dts=[(0, 0.01)]))
    data = valid.read_bytes()
    rng = random.Random(seed)
    path = tmp_path / "mutant.jsonl"
    for _ in range(cases):
        path.write_bytes(mutate(data, rng))
        try:
            log = read_input_file(path)
        except InputFileError as exc:
            assert str(path) in str(exc)
        else:
            write_input_file(tmp_path / "again.jsonl", log)  # what reads, writes back
            assert read_input_file(tmp_path / "again.jsonl") == log


def fuzz_action_maps(tmp_path, cases: int, seed: int) -> None:
    rng = random.Random(seed)
    sources = {
        ".toml": b'[actions]\nfire = ["space", "mouse_left"]\nleft = "a"\n',
        ".json": b'{"actions": {"fire": ["space", "mouse_left"], "left": "a"}}',
    }
    for _ in range(cases):
        suffix = rng.choice(sorted(sources))
        path = tmp_path / f"keys{suffix}"
        path.write_bytes(mutate(sources[suffix], rng))
        try:
            load_action_map(path)
        except ActionMapError as exc:
            assert str(path) in str(exc)


def test_mutated_input_files_fail_cleanly(tmp_path):
    fuzz_input_files(tmp_path, 250, seed=1)


def test_mutated_action_maps_fail_cleanly(tmp_path):
    fuzz_action_maps(tmp_path, 150, seed=2)


@slow
@pytest.mark.slow
def test_long_fuzz_campaign(tmp_path):
    fuzz_input_files(tmp_path, 50_000, seed=3)
    fuzz_action_maps(tmp_path, 30_000, seed=4)
