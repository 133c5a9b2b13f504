"""``resolve_inside`` / ``read_inside``: names from untrusted files (FBX textures, glTF uris,
BMFont pages) stay in their file's folder, are read only as bounded regular files, and errors
name them as given, never as absolute machine paths."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hang_guard import raised_within
from sinewy.core.paths import OutsideFolderError, read_inside, resolve_inside


@pytest.fixture
def pack(tmp_path: Path) -> Path:
    (tmp_path / "pack" / "textures").mkdir(parents=True)
    (tmp_path / "pack" / "textures" / "a.png").write_bytes(b"inside")
    (tmp_path / "private").mkdir()
    (tmp_path / "private" / "photo.png").write_bytes(b"secret")
    return tmp_path / "pack"


@pytest.mark.parametrize("name", ["textures/a.png", "textures\\a.png",
                                  "./textures/../textures/a.png"])
def test_names_inside_resolve(pack: Path, name: str) -> None:
    assert resolve_inside(pack, name) == (pack / "textures" / "a.png").resolve()
    assert read_inside(pack, name, max_bytes=100) == b"inside"


@pytest.mark.parametrize("name", ["../private/photo.png", "..\\private\\photo.png",
                                  "textures/../../private/photo.png", "C:\\private\\photo.png",
                                  "c:photo.png", "", " ", "a\0b"])
def test_names_that_leave_are_refused(pack: Path, name: str) -> None:
    with pytest.raises(OutsideFolderError) as error:
        read_inside(pack, name, max_bytes=100)
    assert repr(name) in str(error.value) and str(pack.parent) not in str(error.value)


def test_an_absolute_name_is_refused_even_when_it_exists(pack: Path) -> None:
    target = str(pack.parent / "private" / "photo.png")
    with pytest.raises(OutsideFolderError, match="absolute"):
        resolve_inside(pack, target)


def test_a_symlink_out_of_the_folder_is_refused(pack: Path) -> None:
    os.symlink(pack.parent / "private" / "photo.png", pack / "link.png")
    with pytest.raises(OutsideFolderError, match="leaves"):
        read_inside(pack, "link.png", max_bytes=100)


def test_size_is_checked_before_reading(pack: Path) -> None:
    big = pack / "big.png"
    with open(big, "wb") as file:
        file.truncate(3 << 30)  # 3 GB sparse: reading it whole would take that much memory
    with pytest.raises(OSError, match=r"'big.png': 3221225472 bytes, more than 1000"):
        read_inside(pack, "big.png", max_bytes=1000)


def test_a_fifo_is_refused_without_opening_it(pack: Path) -> None:
    os.mkfifo(pack / "pipe.png")
    error = raised_within(lambda: read_inside(pack, "pipe.png", max_bytes=100))
    assert isinstance(error, OSError) and "not a regular file" in str(error)
    with pytest.raises(OSError, match="not a regular file"):
        read_inside(pack, "textures", max_bytes=100)  # a folder neither


def test_missing_names_the_name_only(pack: Path) -> None:
    with pytest.raises(FileNotFoundError) as error:
        read_inside(pack, "textures/none.png", max_bytes=100, what="texture")
    assert str(error.value) == "[Errno 2] texture 'textures/none.png' not found"
