"""The hi-score, kept between runs in a small JSON file, written atomically.

Where: ``$INVADERS_HISCORE`` when set, else ``$XDG_DATA_HOME/sinewy-invaders/hiscore.json``
(``~/.local/share/sinewy-invaders/hiscore.json`` when ``XDG_DATA_HOME`` is not set). A file
that cannot be read or is not a hi-score file is ignored with one warning naming it and what is
wrong, and the game starts from 0. Only a regular file of at most ``MAX_BYTES`` is read (a
FIFO or a huge file is such a warning, never a hang). Saving writes a new file atomically
without following a symlink, and replaces only a file of ours (one naming ``FORMAT``, even if
damaged): a link, a folder or another file at the path is left alone, with a warning.
"""

from __future__ import annotations

import json
import logging
import os
import reprlib
from pathlib import Path

from sinewy.core.fileio import read_regular, write_atomic

FORMAT = "sinewy-invaders-hiscore"
VERSION = 1
MAX_SCORE = 10**9
MAX_BYTES = 1 << 16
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
        text = read_regular(path, MAX_BYTES, "a hi-score file").decode("utf-8")
    except FileNotFoundError:
        return 0
    except (OSError, ValueError) as exc:  # ValueError: not regular, too large, not UTF-8
        return _ignored(path, f"cannot be read ({exc})")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:  # bad JSON, too many digits, too deep
        return _ignored(path, f"is not JSON ({str(exc).splitlines()[0]})")
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        return _ignored(path, f"is not a hi-score file (expected an object with format "
                              f"{FORMAT!r})")
    if data.get("version") != VERSION:
        version = reprlib.repr(data.get("version"))
        return _ignored(path, f"has version {version}, expected {VERSION}")
    score = data.get("hi_score")
    if type(score) is not int or not 0 <= score < MAX_SCORE:
        return _ignored(path, f"field 'hi_score' is {reprlib.repr(score)}, expected a whole "
                              f"number from 0 to {MAX_SCORE - 1}")
    return score


def save_hiscore(path: Path, score: int) -> None:
    """Write ``score`` to ``path`` atomically (making its folder), not following a symlink;
    ``FileExistsError`` when something other than a hi-score file is at ``path``."""
    if path.is_symlink() or (path.exists() and not _ours(path)):
        what = "a symbolic link" if path.is_symlink() else "not a hi-score file"
        raise FileExistsError(f"{path} is {what}; it is left as it is (remove it, or name "
                              f"another file with INVADERS_HISCORE)")
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"format": FORMAT, "version": VERSION, "hi_score": int(score)}
    write_atomic(path, json.dumps(data) + "\n", follow_symlinks=False)


def _ours(path: Path) -> bool:
    """Whether the file at ``path`` is a hi-score file, possibly damaged: a small regular file,
    empty or naming ``FORMAT``."""
    try:
        data = read_regular(path, MAX_BYTES, "a hi-score file")
    except (OSError, ValueError):
        return False
    return not data.strip() or FORMAT.encode() in data


def _ignored(path: Path, problem: str) -> int:
    log.warning("invaders: hi-score file %s %s; starting from 0", path, problem)
    return 0
