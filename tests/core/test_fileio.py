"""Atomic writes: the old file or the complete new one, never half of it, and no leftovers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from sinewy.core.fileio import atomic_path, write_atomic


def test_write_atomic_replaces_bytes_and_text(tmp_path: Path) -> None:
    target = tmp_path / "out.bin"
    write_atomic(target, b"old")
    write_atomic(target, "new \u00e9")
    assert target.read_text(encoding="utf-8") == "new \u00e9"
    assert os.listdir(tmp_path) == ["out.bin"]


def test_failure_keeps_the_old_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "frame.png"
    target.write_bytes(b"previous")
    with pytest.raises(RuntimeError, match="encoder died"), atomic_path(target) as temporary:
        temporary.write_bytes(b"half a fr")
        raise RuntimeError("encoder died")
    assert target.read_bytes() == b"previous"
    assert os.listdir(tmp_path) == ["frame.png"]


def test_new_files_get_the_usual_permissions(tmp_path: Path) -> None:
    target = tmp_path / "asset.snw"
    write_atomic(target, b"x")
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask


def test_missing_folder_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        write_atomic(tmp_path / "no" / "such" / "file", b"x")


def test_missing_folder_error_names_the_target_not_the_temporary(tmp_path: Path) -> None:
    target = tmp_path / "no" / "file.snw"
    expected = r"file\.snw: cannot write, the folder .*no does not exist"
    with pytest.raises(FileNotFoundError, match=expected) as e:
        write_atomic(target, b"x")
    assert ".tmp" not in str(e.value)


def test_replacing_a_file_keeps_its_permissions(tmp_path: Path) -> None:
    target = tmp_path / "run.sh"
    target.write_text("old")
    target.chmod(0o750)
    write_atomic(target, "new")
    assert target.stat().st_mode & 0o777 == 0o750


def test_a_folder_as_target_is_named(tmp_path: Path) -> None:
    with pytest.raises(IsADirectoryError, match=f"{tmp_path}: cannot write, it is a folder"):
        write_atomic(tmp_path, b"x")
    assert os.listdir(tmp_path) == []


def test_a_symlink_keeps_pointing_at_the_new_file(tmp_path: Path) -> None:
    real = tmp_path / "real.snw"
    real.write_bytes(b"old")
    link = tmp_path / "link.snw"
    link.symlink_to(real)
    write_atomic(link, b"new")
    assert link.is_symlink() and real.read_bytes() == b"new"


def test_a_stream_target_is_written_into_not_replaced(tmp_path: Path) -> None:
    """A FIFO (like /dev/stdout or a pipe) receives the data and stays a FIFO."""
    import stat
    import threading

    fifo = tmp_path / "stream"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    write_atomic(fifo, b"frame data")
    reader.join(timeout=10)
    assert received == [b"frame data"]
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert sorted(os.listdir(tmp_path)) == ["stream"]
