"""Hot reload: the ``Watcher`` resource keeps the files a running game loaded and what to do when
one changes on disk. ``sinewy run --watch`` (and ``sinewy view``) insert it; a plugin that loads
a file registers it with ``watch_file(app, path, reload)``, which does nothing when the App
does not watch. The watcher polls the files' modification time and size, at most every
``interval`` seconds of wall time, at the start of a frame, so a reload never lands inside a
stage. A reload that raises keeps what was loaded before and reports the error once per change.

Polling, not an OS notification thread (watchfiles): a game watches tens of files, a ``stat`` of
each a quarter second costs microseconds, and it needs no thread to hand changes to the frame.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

INTERVAL = 0.25  # seconds of wall time between two polls


@dataclass
class _Watched:
    path: Path
    reloads: list[tuple[str, Callable[[Path], Any]]]
    stamp: tuple[int, int] | None
    failed: tuple[int, int] | None = None  # the stamp whose reload failed (reported once)


@dataclass
class Watcher:
    """Resource: watched files and their reload callbacks. ``reloaded`` counts successful
    reloads and ``errors`` keeps the last error line of each failed one (for tests and tools)."""

    interval: float = INTERVAL
    reloaded: int = 0
    errors: list[str] = field(default_factory=list)
    _files: dict[Path, _Watched] = field(default_factory=dict)
    _last: float = 0.0

    def watch(self, path: str | os.PathLike[str], reload: Callable[[Path], Any], *,
              what: str = "file") -> None:
        """Call ``reload(path)`` whenever ``path`` changes (several callbacks per file may be
        registered; each runs, in order). ``what`` names it in messages."""
        resolved = Path(path).resolve()
        watched = self._files.get(resolved)
        if watched is None:
            self._files[resolved] = _Watched(resolved, [(what, reload)], _stamp(resolved))
        else:
            watched.reloads.append((what, reload))

    @property
    def files(self) -> list[Path]:
        """Every watched file."""
        return list(self._files)

    def poll(self, *, force: bool = False) -> list[Path]:
        """Reload what changed since the last poll (not more often than ``interval`` unless
        ``force``); the changed files."""
        now = time.perf_counter()
        if not force and now - self._last < self.interval:
            return []
        self._last = now
        changed = []
        for watched in self._files.values():
            stamp = _stamp(watched.path)
            if stamp == watched.stamp or stamp is None or stamp == watched.failed:
                continue  # unchanged, or gone (an editor mid-save): wait for it to come back
            changed.append(watched.path)
            try:
                for _, reload in watched.reloads:
                    reload(watched.path)
            except Exception as error:  # a bad file: keep the old one, say so once
                watched.failed = stamp
                reason = str(error).removeprefix(f"{watched.path}: ")  # named once
                message = f"{watched.path}: not reloaded, kept the previous one: {reason}"
                self.errors.append(message)
                print(f"sinewy: {message}", file=sys.stderr)
                continue
            watched.stamp, watched.failed = stamp, None
            self.reloaded += 1
        return changed


def _stamp(path: Path) -> tuple[int, int] | None:
    try:
        status = path.stat()
    except OSError:
        return None
    return status.st_mtime_ns, status.st_size


def watch_file(app: Any, path: str | os.PathLike[str], reload: Callable[[Path], Any], *,
               what: str = "file") -> None:
    """Register ``path`` with the App's ``Watcher`` if it has one (else nothing)."""
    if app is not None and app.has_resource(Watcher):
        app.resource(Watcher).watch(path, reload, what=what)


def poll_watched(app: Any) -> None:
    """INPUT (first): reload the watched files that changed."""
    app.resource(Watcher).poll()
