"""Input files: recorded sessions and hand-written scripts, as JSON lines.

Line 1 is the header ``{"format": "sinewy-input", "version": 2, ...}`` with optional
``frames`` (how many frames the session ran) and ``fixed_dt`` (the update step it ran with); every
further line is one timed event (see :mod:`sinewy.input.events`) or a clock line
``{"frame": N, "dt": seconds}``: from frame N on, each frame lasted ``dt`` (until the next clock
line), so that a replay can run the recorded frame times. Blank lines are ignored. Files are
written atomically (temp file + ``os.replace``) and deterministically.

Reading streams the file line by line within stated bounds (``MAX_LINE_BYTES`` per line,
``MAX_EVENTS`` lines, integers of at most ``MAX_DIGITS`` digits), so memory follows the events
kept, and every error names the file and line and echoes at most a short excerpt.
"""

from __future__ import annotations

import json
import math
import os
import reprlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from sinewy.core.fileio import write_atomic
from sinewy.core.paths import UserFileError
from sinewy.input.events import EventFormatError, TimedEvent, event_from_json, event_to_json

FORMAT = "sinewy-input"
#: The version written: 2 added gamepad events; version 1 files (no gamepads) are read too.
VERSION = 2
VERSIONS = (1, 2)
#: Longest line of an input file, in bytes (an event line is about 40).
MAX_LINE_BYTES = 1 << 16
#: Most event and clock lines in one file (about 9 hours of 60 frames a second, each with a
#: cursor move); the events read take about 200 bytes each.
MAX_EVENTS = 2_000_000
#: Longest integer in an input file, in digits.
MAX_DIGITS = 18
#: Most frames a header may count (as many as event lines: about 9 hours at 60 a second).
MAX_FRAMES = MAX_EVENTS
#: Longest frame a clock line may give, in seconds (a day: a machine asleep mid-session).
MAX_FRAME_DT = 86400.0


class InputFileError(UserFileError):
    """An input file that cannot be read; the message names the file, the line and the problem."""


@dataclass(frozen=True)
class InputLog:
    """The content of an input file: timed events in frame order, the header's facts and the
    frame times as change points ``(first frame, dt)`` (empty for a script without them)."""

    events: list[TimedEvent]
    frames: int | None = None
    fixed_dt: float | None = None
    frame_dts: list[tuple[int, float]] = field(default_factory=list)


def write_input_file(path: str | os.PathLike[str], log: InputLog) -> None:
    """Write ``log`` to ``path`` atomically: a reader never sees a half-written file."""
    path = Path(path)
    header: dict[str, object] = {"format": FORMAT, "version": VERSION}
    if log.frames is not None:
        header["frames"] = log.frames
    if log.fixed_dt is not None:
        header["fixed_dt"] = log.fixed_dt
    clock = [({"frame": frame, "dt": dt}, frame) for frame, dt in log.frame_dts]
    timed = [(event_to_json(frame, event), frame) for frame, event in log.events]
    body = sorted(clock + timed, key=lambda line: line[1])  # stable: clock line first
    lines = [header, *(obj for obj, _ in body)]
    text = "".join(json.dumps(obj, separators=(",", ":")) + "\n" for obj in lines)
    write_atomic(path, text)


def read_input_file(path: str | os.PathLike[str]) -> InputLog:
    """Read and validate an input file; events come back sorted by frame (stable)."""
    path = Path(path)
    try:
        with path.open("rb") as data:
            return _read(path, data)
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read input file: {exc.strerror or exc}") from None


def _read(path: Path, data: BinaryIO) -> InputLog:
    lines = _objects(path, data)
    first = next(lines, None)
    if first is None:
        raise InputFileError(f"{path}: empty; expected a header line {_header_hint()}")
    frames, fixed_dt = _check_header(path, *first)
    events: list[TimedEvent] = []
    frame_dts: dict[int, float] = {}
    for count, (n, obj) in enumerate(lines, 1):
        where = f"{path}:{n}"
        if count > MAX_EVENTS:
            raise InputFileError(f"{where}: more than {MAX_EVENTS} events and clock lines")
        if isinstance(obj, dict) and "dt" in obj:
            frame, dt = _clock_line(obj, where)
            if frame in frame_dts:
                raise InputFileError(f"{where}: a second clock line for frame {frame}")
            frame_dts[frame] = dt
        else:
            try:
                frame, event = event_from_json(obj, where)
            except EventFormatError as exc:
                raise InputFileError(str(exc)) from None
            events.append((frame, event))
        if frames is not None and frame >= frames:
            raise InputFileError(
                f"{where}: line for frame {frame} but the header says the session ran "
                f"{frames} frames (0..{frames - 1})"
            )
    events.sort(key=lambda timed: timed[0])
    return InputLog(events, frames, fixed_dt, sorted(frame_dts.items()))


def _objects(path: Path, data: BinaryIO) -> Iterator[tuple[int, object]]:
    """(line number, parsed JSON) of every non-blank line, read one line at a time."""
    n = 0
    while raw := data.readline(MAX_LINE_BYTES + 2):
        n += 1
        if len(raw.rstrip(b"\r\n")) > MAX_LINE_BYTES:
            raise InputFileError(f"{path}:{n}: line longer than {MAX_LINE_BYTES} bytes")
        try:
            line = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputFileError(f"{path}:{n}: not UTF-8 text (byte {exc.start + 1} of the "
                                 "line)") from None
        if line.strip():
            yield n, _parse_line(path, n, line)


def _clock_line(obj: dict, where: str) -> tuple[int, float]:
    frame, dt = obj.get("frame"), obj.get("dt")
    if sorted(obj) != ["dt", "frame"] or not _is_int(frame) or frame < 0:
        raise InputFileError(
            f"{where}: a clock line is {{\"frame\": N >= 0, \"dt\": seconds}}, "
            f"got {reprlib.repr(obj)}"
        )
    if not (_is_number(dt) and 0 <= dt <= MAX_FRAME_DT):
        raise InputFileError(
            f"{where}: field 'dt' must be a number of seconds from 0 to {MAX_FRAME_DT:g}, got "
            f"{reprlib.repr(dt)}"
        )
    if frame >= MAX_FRAMES:
        raise InputFileError(f"{where}: field 'frame' must be below {MAX_FRAMES}, got {frame}")
    return frame, float(dt)


class _LongNumber(ValueError):
    """An integer of more than ``MAX_DIGITS`` digits (raised while parsing)."""


def _integer(text: str) -> int:
    if len(text.lstrip("-")) > MAX_DIGITS:
        raise _LongNumber(text)
    return int(text)


_DECODER = json.JSONDecoder(parse_int=_integer)


def _parse_line(path: Path, n: int, line: str) -> object:
    try:
        return _DECODER.decode(line)
    except json.JSONDecodeError as exc:
        raise InputFileError(
            f"{path}:{n}: not valid JSON ({exc.msg} at column {exc.colno})"
        ) from None
    except _LongNumber as exc:
        raise InputFileError(
            f"{path}:{n}: integer {reprlib.repr(str(exc))} has more than {MAX_DIGITS} digits"
        ) from None
    except RecursionError:
        raise InputFileError(f"{path}:{n}: JSON nested too deeply") from None


def _header_hint() -> str:
    return json.dumps({"format": FORMAT, "version": VERSION})


def _check_header(path: Path, n: int, header: object) -> tuple[int | None, float | None]:
    where = f"{path}:{n}"
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise InputFileError(f"{where}: expected the header {_header_hint()} as the first line")
    version = header.get("version")
    if not _is_int(version) or version not in VERSIONS:
        raise InputFileError(
            f"{where}: format version {reprlib.repr(version)} not supported (expected "
            f"{' or '.join(map(str, VERSIONS))})"
        )
    frames = header.get("frames")
    if frames is not None and (not _is_int(frames) or not 0 <= frames <= MAX_FRAMES):
        raise InputFileError(
            f"{where}: header field 'frames' must be an integer from 0 to {MAX_FRAMES}, got "
            f"{reprlib.repr(frames)}"
        )
    fixed_dt = header.get("fixed_dt")
    if fixed_dt is not None and not (_is_number(fixed_dt) and 0 < fixed_dt <= MAX_FRAME_DT):
        raise InputFileError(
            f"{where}: header field 'fixed_dt' must be a number of seconds > 0 and at most "
            f"{MAX_FRAME_DT:g}, got {reprlib.repr(fixed_dt)}"
        )
    return frames, None if fixed_dt is None else float(fixed_dt)


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
