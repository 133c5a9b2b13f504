"""Atomic file writes: a file is either its old self or completely new, never half-written;
and bounded reads of the small files users give (``read_small``, ``toml_table``)."""

from __future__ import annotations

import os
import stat
import tempfile
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | os.PathLike[str], *, follow_symlinks: bool = True
                ) -> Iterator[Path]:
    """A temporary file beside ``path`` for the block to write (by name: ``open``, Pillow's
    ``save``...). When the block succeeds the file is synced and renamed over ``path``; when it
    raises, the temporary file is removed and ``path`` is left as it was. A replaced file keeps
    its permissions; a new one gets the usual ``0o666 & ~umask``. A symlink keeps pointing at
    the (new) file; a stream target (FIFO, device such as ``/dev/stdout``) is written directly.
    With ``follow_symlinks=False`` no link is followed: a link or a stream at ``path`` is
    replaced by the new file (what it pointed to is left alone)."""
    path = Path(path)
    if path.is_dir() and (follow_symlinks or not path.is_symlink()):
        raise IsADirectoryError(f"{path}: cannot write, it is a folder")
    if not follow_symlinks:
        path = path.parent.resolve() / path.name  # the folder resolved, never the name
    elif path.exists() and not path.is_file():
        # a stream (a FIFO, a device, /dev/stdout): there is no file to replace, write into it
        yield path
        return
    else:
        path = path.resolve()  # through symlinks: replace the file a link names, not the link
    try:
        handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path}: cannot write, the folder {path.parent} does not exist"
        ) from None
    os.close(handle)
    temporary = Path(name)
    try:
        try:
            mode = stat.S_IMODE(path.stat().st_mode)
            if not follow_symlinks and path.is_symlink():
                raise FileNotFoundError  # the link's target's mode is not this file's
        except FileNotFoundError:
            mask = os.umask(0)
            os.umask(mask)
            mode = 0o666 & ~mask
        os.chmod(temporary, mode)  # mkstemp makes 0600
        yield temporary
        with open(temporary, "rb+") as written:
            os.fsync(written.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike[str], data: bytes | str, *,
                 follow_symlinks: bool = True) -> None:
    """Write ``data`` (bytes, or text as UTF-8) to ``path`` atomically (see ``atomic_path``)."""
    with atomic_path(path, follow_symlinks=follow_symlinks) as temporary:
        if isinstance(data, str):
            temporary.write_text(data, encoding="utf-8")
        else:
            temporary.write_bytes(data)



def read_small(path: str | os.PathLike[str], what: str, limit: int = 1 << 20) -> bytes:
    """The bytes of the small file at ``path`` (a user's: at most ``limit`` read); a
    ``ValueError`` line naming the file when it cannot be read or is larger (``what``: the kind
    of file, for the message)."""
    path = Path(path)
    try:
        with path.open("rb") as handle:
            data = handle.read(limit + 1)
    except OSError as error:
        raise ValueError(f"{path}: cannot read the {what}: {error.strerror or error}") from None
    if len(data) > limit:
        raise ValueError(f"{path}: over {limit} bytes: expected a small {what}")
    return data


def toml_table(data: bytes, path: str | os.PathLike[str]) -> dict:
    """``data`` (read from ``path``) parsed as TOML; a ``ValueError`` line when it is not."""
    try:
        return tomllib.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"{path}: not a TOML file: {' '.join(str(error).split())}") from None


def read_regular(path: str | os.PathLike[str], limit: int, what: str,
                 error: type[Exception] = ValueError) -> bytes:
    """The bytes of ``path`` (``what`` it should be, e.g. "a WAV or OGG sound file") when it
    is a regular file of at most ``limit`` bytes. It is opened without blocking, so a FIFO
    never hangs, and nothing is read when it states more than ``limit`` bytes. A missing file is a
    ``FileNotFoundError``; a folder, a FIFO or device, or a larger file is ``error``; every
    message names the file."""
    path = Path(path)
    try:
        handle = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: not found, expected {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder, expected {what}") from None
    try:
        status = os.fstat(handle)
        mode = status.st_mode
        if stat.S_ISDIR(mode):
            raise error(f"{path}: is a folder, expected {what}")
        if not stat.S_ISREG(mode):
            raise error(f"{path}: is not a regular file (a FIFO, device or socket), "
                        f"expected {what}")
        data = b""
        if status.st_size <= limit:  # read one byte more than stated: it may have grown
            with os.fdopen(os.dup(handle), "rb") as file:
                data = file.read(status.st_size + 1)
    finally:
        os.close(handle)
    if status.st_size > limit or len(data) > limit:
        raise error(f"{path}: is larger than {limit} bytes, the most read as {what}")
    return data
