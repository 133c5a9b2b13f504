"""Clip events from a sidecar file beside the source: ``hero.fbx`` -> ``hero.events.toml``.

    [Walk]              # a clip's name (or a unique part of it, any case)
    left_foot = 0.12    # seconds into the clip
    right_foot = 0.58

The converter stores them in the ``.snw`` (``Clip.event_names`` / ``event_times``, sections
120-121 of docs/format.md) and the sidecar's sha256 joins the conversion options, so editing it
converts again. The file is the user's: anything wrong is one ``ConvertError`` line naming it
and the field.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
from sinewy.core.assets import Clip
from sinewy.core.fileio import read_small, toml_table

from .errors import ConvertError


def sidecar_path(src: Path) -> Path:
    """Where the events of ``src`` are read from."""
    return src.with_name(f"{src.stem}.events.toml")


def read_sidecar(src: Path) -> tuple[dict[str, dict[str, float]], str] | None:
    """The events beside ``src`` (``{clip: {name: seconds}}``) and the file's sha256; None
    without a sidecar."""
    path = sidecar_path(src)
    if not path.exists() and not path.is_symlink():
        return None
    if path.is_symlink() or not path.is_file():
        raise ConvertError(f"{path}: expected a plain events file beside the source, not a link "
                       "or a folder")
    try:
        data = read_small(path, "events file")
        table = toml_table(data, path)
    except ValueError as error:
        raise ConvertError(str(error)) from None
    events: dict[str, dict[str, float]] = {}
    for clip, times in table.items():
        if not isinstance(times, dict):
            raise ConvertError(f"{path}: {clip}: expected a table of event = seconds")
        for name, value in times.items():
            if isinstance(value, bool) or not isinstance(value, int | float) or \
                    not math.isfinite(value):
                raise ConvertError(f"{path}: {clip}.{name}: expected seconds, got {value!r}")
        events[clip] = {name: float(value) for name, value in times.items()}
    return events, hashlib.sha256(data).hexdigest()


def apply_events(clips: list[Clip], events: dict[str, dict[str, float]],
                 where: Path) -> list[Clip]:
    """``clips`` with the events of ``events`` (by clip name), sorted by time."""
    chosen: dict[int, dict[str, float]] = {}
    names = [clip.name for clip in clips]
    for key, times in events.items():
        index = _clip_index(names, key, where)
        if index in chosen:
            raise ConvertError(f"{where}: {key}: clip {names[index]!r} is given twice")
        duration = clips[index].duration
        for name, seconds in times.items():
            if not 0.0 <= seconds <= duration:
                raise ConvertError(f"{where}: {key}.{name}: {seconds} s, expected 0..{duration:g} "
                               f"(the duration of {names[index]!r})")
        chosen[index] = times
    out = list(clips)
    for index, times in chosen.items():
        ordered = sorted(times.items(), key=lambda item: item[1])
        out[index] = replace(clips[index], event_names=[n for n, _ in ordered],
                             event_times=np.array([t for _, t in ordered], np.float64))
    return out


def _clip_index(names: list[str], key: str, where: Path) -> int:
    exact = [i for i, name in enumerate(names) if name == key]
    found = exact or [i for i, name in enumerate(names) if key.lower() in name.lower()]
    if len(found) == 1:
        return found[0]
    listing = ", ".join(repr(n) for n in names) or "none"
    what = "matches several clips" if found else "matches no clip"
    raise ConvertError(f"{where}: [{key}] {what} (clips: {listing})")
