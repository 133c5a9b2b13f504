"""The hi-score, kept between runs in a small JSON file, written atomically.

Where: ``$INVADERS_HISCORE`` when set, else ``$XDG_DATA_HOME/sinewy-invaders/hiscore.json``
(``~/.local/share/sinewy-invaders/hiscore.json`` when ``XDG_DATA_HOME`` is not set). A file
that cannot be read or is not a hi-score file is ignored with one warning naming it and what is
wrong (the game starts from 0 and writes a good file over it at the next hi-score).
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from sinewy.core.fileio import write_atomic

FORMAT = "sinewy-invaders-hiscore"
VERSION = 1
MAX_SCORE = 10**9
log = logging.getLogger("sinewy.invaders")


def hiscore_path(environ: dict[str, str] | None = None) -> Path:
    """The hi-score file of this user (see the module docstring)."""
    environ = os.environ if environ is None else environ
    if environ.get("INVADERS_HISCORE"):
        return Path(environ["INVADERS_HISCORE"])
    data = environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(data) / "sinewy-invaders" / "hiscore.json"


def load_hiscore(path: Path) -> int:
    """The hi-score stored at ``path``: 0 when there is no file, 0 with a warning when the file
    is unreadable or not a hi-score file."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return 0
    except (OSError, UnicodeDecodeError) as exc:
        return _ignored(path, f"cannot be read ({exc})")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        return _ignored(path, f"is not JSON ({exc})")
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        return _ignored(path, f"is not a hi-score file (expected an object with format "
                              f"{FORMAT!r})")
    if data.get("version") != VERSION:
        return _ignored(path, f"has version {data.get('version')!r}, expected {VERSION}")
    score = data.get("hi_score")
    if type(score) is not int or not 0 <= score < MAX_SCORE:
        return _ignored(path, f"field 'hi_score' is {score!r}, expected a whole number from 0 "
                              f"to {MAX_SCORE - 1}")
    return score


def save_hiscore(path: Path, score: int) -> None:
    """Write ``score`` to ``path`` atomically (making its folder)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "version": VERSION, "hi_score": int(score)}
    write_atomic(path, json.dumps(data) + "\n")


def _ignored(path: Path, problem: str) -> int:
    log.warning("invaders: hi-score file %s %s; starting from 0", path, problem)
    return 0
