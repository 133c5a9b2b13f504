"""Finding a game's files: a plugin's shipped files first, then the game's folder.

``App.resolve_path`` (and ``sinewy.core.app.resolve_path`` for code without an App at hand) is
the one place that turns a name a game gives (a shader, a texture, an asset) into a file.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Iterable, Sequence
from importlib.resources.abc import Traversable
from pathlib import Path


class UserFileError(ValueError):
    """A file from the user (key bindings, a recording, a sound...) that is not what it should
    be; the message names the file and what was expected. ``sinewy run`` prints it as one line
    wherever in the run it is raised."""


class MissingFileError(FileNotFoundError):
    """A file found nowhere; ``looked`` lists every place, in the order they were tried."""

    def __init__(self, what: str, path: Path, looked: Sequence[Path]) -> None:
        super().__init__(errno.ENOENT, f"{what} {str(path)!r} not found", str(path))
        self.what, self.path, self.looked = what, path, list(looked)

    def __str__(self) -> str:
        places = ", ".join(str(place) for place in self.looked)
        return f"{self.what} {str(self.path)!r} not found; looked for {places}"


def find_file(
    path: str | os.PathLike[str],
    *,
    shipped: Iterable[Traversable | str | os.PathLike[str]] = (),
    folder: str | os.PathLike[str] | None = None,
    what: str = "file",
) -> Path:
    """``path`` itself when absolute; else the first existing file of ``shipped``/``path`` (in
    order), then ``folder``/``path`` (the current folder when ``folder`` is None).
    ``MissingFileError`` names ``what`` and every place tried."""
    path = Path(path)
    folders = [*(Path(str(f)) for f in shipped), Path(folder) if folder else Path.cwd()]
    places = [path] if path.is_absolute() else [f / path for f in folders]
    for place in places:
        if place.is_file():
            return place
    raise MissingFileError(what, path, places)
