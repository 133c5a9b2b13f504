"""Finding a game's files: a plugin's shipped files first, then the game's folder.

``App.resolve_path`` (and ``sinewy.core.app.resolve_path`` for code without an App at hand) is
the one place that turns a name a game gives (a shader, a texture, an asset) into a file.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterable, Sequence
from importlib.resources.abc import Traversable
from pathlib import Path

from sinewy.core.errors import SinewyError


class UserFileError(SinewyError, ValueError):
    """A file from the user (key bindings, a recording, a sound...) that is not what it should
    be; the message names the file and what was expected. ``sinewy run`` prints it as one line
    wherever in the run it is raised."""


class MissingFileError(SinewyError, FileNotFoundError):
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


class OutsideFolderError(SinewyError, ValueError):
    """A name that points out of the folder it must stay in; the message names it as given."""


def resolve_inside(folder: str | os.PathLike[str], name: str, *, what: str = "file") -> Path:
    """``folder``/``name`` with symlinks resolved, when that lies inside ``folder`` (also
    resolved); else ``OutsideFolderError``. ``name`` is a name from an untrusted file (an FBX
    texture, a glTF ``uri``, a BMFont page): ``\\`` counts as a separator, and an absolute
    name, a drive, ``..`` or a symlink that leaves the folder is refused. Existence is not
    checked (``read_inside`` reads)."""
    if "\0" in name or not name.strip():
        raise OutsideFolderError(f"{what} {name!r}: expected a file name")
    parts = name.replace("\\", "/")
    if parts.startswith("/") or (len(parts) > 1 and parts[1] == ":"):
        raise OutsideFolderError(f"{what} {name!r}: an absolute name; expected one relative to "
                                 "its file's folder")
    root = Path(folder).resolve()
    path = (root / parts).resolve()
    if not path.is_relative_to(root):
        raise OutsideFolderError(f"{what} {name!r} leaves its file's folder")
    return path


def read_inside(folder: str | os.PathLike[str], name: str, *, max_bytes: int,
                what: str = "file") -> bytes:
    """The bytes of the regular file ``resolve_inside(folder, name)``, at most ``max_bytes``
    (``read_bounded``). ``OutsideFolderError`` for a name outside; ``OSError`` whose message
    names ``name`` as given, never the absolute path."""
    return read_bounded(resolve_inside(folder, name, what=what), max_bytes=max_bytes,
                        what=f"{what} {name!r}")


def read_bounded(path: str | os.PathLike[str], *, max_bytes: int, what: str | None = None) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` (checked from its size
    before reading, and again while reading; a FIFO is never opened). ``OSError`` whose
    message (``strerror``) begins with ``what`` (default: the path) for a missing file, one
    that is not a regular file, one too large or one that cannot be read."""
    label = str(path) if what is None else what
    try:
        size = _regular_size(os.stat(path), label)
        if size > max_bytes:
            raise OSError(errno.EFBIG, f"{label}: {size} bytes, more than {max_bytes}")
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, f"{label} not found") from None
    except OSError as error:
        if error.errno in (errno.EFBIG, errno.EINVAL):
            raise
        raise OSError(error.errno, f"{label}: cannot be read ({error.strerror})") from None
    with os.fdopen(fd, "rb") as file:
        size = _regular_size(os.fstat(fd), label)  # the file opened is the one checked
        data = file.read(min(size, max_bytes) + 1)  # read(n) sets n bytes aside at once
    if len(data) > max_bytes:
        raise OSError(errno.EFBIG, f"{label}: more than {max_bytes} bytes")
    return data


def _regular_size(status: os.stat_result, label: str) -> int:
    if not stat.S_ISREG(status.st_mode):
        raise OSError(errno.EINVAL, f"{label} is not a regular file")
    return status.st_size
