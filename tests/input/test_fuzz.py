"""Mutation fuzz of input files and action maps: bad bytes give the module's error, never a crash,
and whatever loads means what its text says, as read by a separate, plain reader here.

Two mutators: ``mutate`` breaks bytes (most cases must fail cleanly); ``rephrase`` keeps a file
valid in ways a person or another tool would write it (other numbers, names in other case or as
aliases, blank lines, reordered or repeated lines, spaces), so most of its cases load and their
meaning is compared. CI runs a few hundred fixed cases and a bounded campaign with a rotating seed;
``SINEWY_LONG=1`` runs the whole campaign.
"""

from __future__ import annotations

import json
import random
import re
import tomllib

import pytest
from campaign import cases, seed
from sinewy.input.actions import ActionMapError, load_action_map
from sinewy.input.events import CursorMove, Press, Release, Scroll, Text
from sinewy.input.recording import InputFileError, InputLog, read_input_file, write_input_file

EVENTS = [
    (0, CursorMove(1.5, 2.25)),
    (1, Press("space")),
    (2, Scroll(0.0, -1.0)),
    (3, Text("ok")),
    (4, Release("space")),
    (4, Press("escape")),
]
TOKENS = [b"{", b"}", b"[", b"]", b",", b":", b'"', b"\n", b"-1", b"1e999", b"NaN", b"null",
          b"true", b'"dt"', b'"frame"', b'"press"', b'"version"', b"\xff", b"\\ud800", b"0"]
SPELLINGS = {b'"space"': [b'"SPACE"', b'" Space "', b'"space"'],
             b'"escape"': [b'"esc"', b'"ESC"', b'"Escape"'],
             b'"mouse_left"': [b'"MOUSE_LEFT"', b'"mouse_left"'],
             b'"a"': [b'"A"', b'"a"']}
_NUMBER = re.compile(rb"(?<![\w.])\d+(\.\d+)?(?![\w.])")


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


def rephrase(data: bytes, rng: random.Random) -> bytes:
    """A rewrite that keeps the file valid, or nearly: the readers must then agree."""
    lines = data.split(b"\n")
    head, body = lines[:1], [line for line in lines[1:] if line]
    for _ in range(rng.randint(1, 3)):
        match rng.randrange(6):
            case 0 if body:  # another number somewhere (a frame, a coordinate, a dt)
                i = rng.randrange(len(body))
                numbers = list(_NUMBER.finditer(body[i]))
                if numbers:
                    m = rng.choice(numbers)
                    new = str(rng.choice([0, 1, 2, 3, 7, 0.5, 12.25])).encode()
                    body[i] = body[i][:m.start()] + new + body[i][m.end():]
            case 1 if body:  # a control name spelt another way
                i = rng.randrange(len(body))
                for name, others in SPELLINGS.items():
                    body[i] = body[i].replace(name, rng.choice(others))
            case 2:  # blank and whitespace-only lines
                body.insert(rng.randrange(len(body) + 1), rng.choice([b"", b"  ", b"\t"]))
            case 3 if len(body) > 1:  # two lines swapped
                i, j = rng.sample(range(len(body)), 2)
                body[i], body[j] = body[j], body[i]
            case 4 if body:  # a line repeated
                i = rng.randrange(len(body))
                body.insert(i, body[i])
            case _ if body:  # spaces around separators
                i = rng.randrange(len(body))
                body[i] = body[i].replace(b",", b" , ").replace(b":", b": ")
    return b"\n".join(head + body) + b"\n"


# ------------------------------------------------------------------ the plain readers


#: The spellings docs/input.md promises (written out here, not taken from the code under test).
ALIASES = {"esc": "escape", "return": "enter", "ctrl": "left_control"}


def canonical(name: str) -> str:
    name = name.strip().lower()
    return ALIASES.get(name, name)


def plain_input_file(data: bytes) -> tuple[list[tuple], int | None, float | None, list]:
    """What an input file says: (events as (frame, kind, value) sorted by frame, frames,
    fixed_dt, clock lines), read with json line by line and nothing else."""
    rows = [json.loads(line) for line in data.decode("utf-8").split("\n") if line.strip()]
    header, body = rows[0], rows[1:]
    events, clock = [], []
    for row in body:
        if "dt" in row:
            clock.append((row["frame"], float(row["dt"])))
            continue
        [(kind, value)] = [(k, v) for k, v in row.items() if k != "frame"]
        if kind in ("press", "release"):
            value = canonical(value)
        elif kind in ("cursor", "scroll"):
            value = (float(value[0]), float(value[1]))
        events.append((row["frame"], kind, value))
    events.sort(key=lambda e: e[0])
    fixed_dt = header.get("fixed_dt")
    return events, header.get("frames"), None if fixed_dt is None else float(fixed_dt), \
        sorted(clock)


def as_rows(log: InputLog) -> list[tuple]:
    kinds = {Press: "press", Release: "release", CursorMove: "cursor", Scroll: "scroll",
             Text: "text"}
    rows = []
    for frame, event in log.events:
        match event:
            case Press(control) | Release(control):
                value = control
            case CursorMove(x, y) | Scroll(x, y):
                value = (x, y)
            case Text(text):
                value = text
        rows.append((frame, kinds[type(event)], value))
    return rows


def plain_action_map(data: bytes, suffix: str) -> dict[str, tuple[str, ...]]:
    text = data.decode("utf-8")
    table = (tomllib.loads(text) if suffix == ".toml" else json.loads(text))["actions"]
    out = {}
    for action, value in table.items():
        names = [value] if isinstance(value, str) else value
        out[action] = tuple(dict.fromkeys(canonical(n) for n in names))
    return out


# ------------------------------------------------------------------ campaigns


def fuzz_input_files(tmp_path, cases: int, seed: int, change, least_loaded: float) -> None:
    valid = tmp_path / "valid.jsonl"
    write_input_file(valid, InputLog(EVENTS, frames=8, fixed_dt=1 / 60, frame_dts=[(0, 0.01)]))
    data = valid.read_bytes()
    rng = random.Random(seed)
    path = tmp_path / "mutant.jsonl"
    loaded = 0
    for _ in range(cases):
        mutant = change(data, rng)
        path.write_bytes(mutant)
        try:
            log = read_input_file(path)
        except InputFileError as exc:
            assert str(exc).startswith(f"{path}"), exc
            continue
        loaded += 1
        events, frames, fixed_dt, clock = plain_input_file(mutant)
        assert (as_rows(log), log.frames, log.fixed_dt, log.frame_dts) == (
            events, frames, fixed_dt, clock), mutant
        write_input_file(tmp_path / "again.jsonl", log)  # what reads, writes back
        assert read_input_file(tmp_path / "again.jsonl") == log
    assert loaded >= least_loaded * cases, f"only {loaded} of {cases} cases loaded"


def fuzz_action_maps(tmp_path, cases: int, seed: int, change, least_loaded: float) -> None:
    rng = random.Random(seed)
    sources = {
        ".toml": b'[actions]\nfire = ["space", "mouse_left"]\nleft = "a"\nquit = "escape"\n',
        ".json": b'{"actions": {"fire": ["space", "mouse_left"],\n"left": "a",\n'
                 b'"quit": "escape"}}\n',
    }
    loaded = 0
    for _ in range(cases):
        suffix = rng.choice(sorted(sources))
        path = tmp_path / f"keys{suffix}"
        mutant = change(sources[suffix], rng)
        path.write_bytes(mutant)
        try:
            parsed = load_action_map(path)
        except ActionMapError as exc:
            assert str(exc).startswith(f"{path}"), exc
            continue
        loaded += 1
        assert parsed.actions == plain_action_map(mutant, suffix), mutant
    assert loaded >= least_loaded * cases, f"only {loaded} of {cases} cases loaded"


def test_mutated_input_files_fail_cleanly_or_mean_what_they_say(tmp_path):
    fuzz_input_files(tmp_path, 250, seed=1, change=mutate, least_loaded=0.0)


def test_rephrased_input_files_mean_what_they_say(tmp_path):
    fuzz_input_files(tmp_path, 250, seed=5, change=rephrase, least_loaded=0.5)


def test_mutated_action_maps_fail_cleanly_or_mean_what_they_say(tmp_path):
    fuzz_action_maps(tmp_path, 150, seed=2, change=mutate, least_loaded=0.0)


def test_rephrased_action_maps_mean_what_they_say(tmp_path):
    fuzz_action_maps(tmp_path, 150, seed=6, change=rephrase, least_loaded=0.5)


@pytest.mark.slow
def test_long_fuzz_campaign(tmp_path):
    for offset, change in ((3, mutate), (7, rephrase)):
        fuzz_input_files(tmp_path, cases(50_000, 150), seed=seed(offset), change=change,
                         least_loaded=0.0)
        fuzz_action_maps(tmp_path, cases(30_000, 100), seed=seed(offset + 1), change=change,
                         least_loaded=0.0)
