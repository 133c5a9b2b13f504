"""Input files: recorded sessions and hand-written scripts, as JSON lines.

Line 1 is the header ``{"format": "sinewy-input", "version": 1, ...}`` with optional
``frames`` (how many frames the session ran) and ``fixed_dt`` (the update step it ran with); every
further line is one timed event (see :mod:`sinewy.input.events`) or a clock line
``{"frame": N, "dt": seconds}``: from frame N on, each frame lasted ``dt`` (until the next clock
line), so that a replay can run the recorded frame times. Blank lines are ignored. Files are
written atomically (temp file + ``os.replace``) and deterministically.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from sinewy.core.fileio import write_atomic
from sinewy.input.events import EventFormatError, TimedEvent, event_from_json, event_to_json

FORMAT = "sinewy-input"
VERSION = 1


class InputFileError(ValueError):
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
        raw = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read input file: {exc}") from None
    rows = [(n, line) for n, line in enumerate(raw.splitlines(), 1) if line.strip()]
    if not rows:
        raise InputFileError(f"{path}: empty; expected a header line {_header_hint()}")
    objects = [(n, _parse_line(path, n, line)) for n, line in rows]
    (header_line, header), body = objects[0], objects[1:]
    frames, fixed_dt = _check_header(path, header_line, header)
    events: list[TimedEvent] = []
    frame_dts: dict[int, float] = {}
    for n, obj in body:
        where = f"{path}:{n}"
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


def _clock_line(obj: dict, where: str) -> tuple[int, float]:
    frame, dt = obj.get("frame"), obj.get("dt")
    if sorted(obj) != ["dt", "frame"] or not _is_int(frame) or frame < 0:
        raise InputFileError(
            f"{where}: a clock line is {{\"frame\": N >= 0, \"dt\": seconds}}, got {obj}"
        )
    if not (_is_number(dt) and dt >= 0):
        raise InputFileError(f"{where}: field 'dt' must be a number of seconds >= 0, got {dt!r}")
    return frame, float(dt)


def _parse_line(path: Path, n: int, line: str) -> object:
    try:
        return json.loads(line)
    except json.JSONDecodeError as exc:
        raise InputFileError(
            f"{path}:{n}: not valid JSON ({exc.msg} at column {exc.colno})"
        ) from None


def _header_hint() -> str:
    return json.dumps({"format": FORMAT, "version": VERSION})


def _check_header(path: Path, n: int, header: object) -> tuple[int | None, float | None]:
    where = f"{path}:{n}"
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise InputFileError(f"{where}: expected the header {_header_hint()} as the first line")
    version = header.get("version")
    if version != VERSION:
        raise InputFileError(
            f"{where}: format version {version!r} not supported (expected {VERSION})"
        )
    frames = header.get("frames")
    if frames is not None and (not _is_int(frames) or frames < 0):
        raise InputFileError(
            f"{where}: header field 'frames' must be an integer >= 0, got {frames!r}"
        )
    fixed_dt = header.get("fixed_dt")
    if fixed_dt is not None and not (_is_number(fixed_dt) and fixed_dt > 0):
        raise InputFileError(
            f"{where}: header field 'fixed_dt' must be a number > 0, got {fixed_dt!r}"
        )
    return frames, None if fixed_dt is None else float(fixed_dt)


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
