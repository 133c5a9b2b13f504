"""The hi-score file: where it lives, written atomically, read back by the next run, a bad
file ignored with one warning naming it, an unwritable one not fatal."""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

import pytest
from driving import Keys, playing, start_game
from invaders.hiscore import hiscore_path, load_hiscore, save_hiscore
from invaders.world import Game


def test_the_file_is_in_the_user_data_folder_unless_named() -> None:
    home = Path.home()
    assert hiscore_path({}) == home / ".local/share/sinewy-invaders/hiscore.json"
    assert hiscore_path({"XDG_DATA_HOME": "/d"}) == Path("/d/sinewy-invaders/hiscore.json")
    assert hiscore_path({"XDG_DATA_HOME": "/d", "INVADERS_HISCORE": "/h.json"}) == Path(
        "/h.json")


def test_saved_and_read_back(tmp_path: Path) -> None:
    path = tmp_path / "new" / "folder" / "hiscore.json"
    assert load_hiscore(path) == 0  # no file yet: no warning either
    save_hiscore(path, 4270)
    assert json.loads(path.read_text()) == {
        "format": "sinewy-invaders-hiscore", "version": 1, "hi_score": 4270}
    assert load_hiscore(path) == 4270
    assert [p.name for p in path.parent.iterdir()] == ["hiscore.json"]  # no temporary left


@pytest.mark.parametrize(("content", "reason"), [
    (b"{\"format\": \"sinewy-invaders-hiscore\", \"ver", "is not JSON"),
    (b"\xff\xfe\x00", "cannot be read"),
    (b"[1, 2]", "is not a hi-score file"),
    (b'{"format": "other", "version": 1, "hi_score": 5}', "is not a hi-score file"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 2, "hi_score": 5}', "version 2"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1, "hi_score": -3}', "'hi_score' is -3"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1, "hi_score": 1.5}', "is 1.5"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1, "hi_score": true}', "is True"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1}', "'hi_score' is None"),
    # hostile: each a short warning, not a traceback
    (b"[" * 5000, "is not JSON (maximum recursion depth exceeded"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1, "hi_score": ' + b"7" * 5000 + b"}",
     "is not JSON (Exceeds the limit (4300 digits) for integer string conversion"),
    (b'{"format": "sinewy-invaders-hiscore", "version": 1, "hi_score": ' + b"7" * 4000 + b"}",
     "field 'hi_score' is 777"),
    (b" " * 70000, "cannot be read (" + "{path}: is larger than 65536 bytes"),
])
def test_a_bad_file_is_ignored_with_a_warning(tmp_path: Path, caplog, content: bytes,
                                              reason: str) -> None:
    path = tmp_path / "hiscore.json"
    path.write_bytes(content)
    with caplog.at_level(logging.WARNING, logger="sinewy.invaders"):
        assert load_hiscore(path) == 0
    [record] = caplog.records
    message = record.getMessage()
    assert str(path) in message and reason.format(path=path) in message, message
    assert len(message) < 400, message


def test_a_fifo_at_the_path_is_a_warning_not_a_hang(tmp_path: Path, caplog) -> None:
    path = tmp_path / "hiscore.json"
    os.mkfifo(path)
    with caplog.at_level(logging.WARNING, logger="sinewy.invaders"):
        assert load_hiscore(path) == 0  # the test would hang here if the FIFO were opened
    assert "is not a regular file (a FIFO" in caplog.records[0].getMessage()
    with pytest.raises(FileExistsError, match="is not a hi-score file; it is left as it is"):
        save_hiscore(path, 10)
    assert path.is_fifo()


def test_saving_never_follows_a_link_nor_replaces_a_foreign_file(tmp_path: Path) -> None:
    precious = tmp_path / "notes.txt"
    precious.write_text("my notes\n")
    link = tmp_path / "hiscore.json"
    link.symlink_to(precious)
    with pytest.raises(FileExistsError, match=f"{link} is a symbolic link; it is left as it"):
        save_hiscore(link, 500)
    assert precious.read_text() == "my notes\n" and link.is_symlink()
    foreign = tmp_path / "other.json"
    foreign.write_text('{"name": "a settings file"}')
    with pytest.raises(FileExistsError, match=r"other\.json is not a hi-score file; it is left"):
        save_hiscore(foreign, 500)
    assert foreign.read_text() == '{"name": "a settings file"}'
    for content in ("", '{"format": "sinewy-invaders-hiscore", "version": 7}', "{\"format"
                    "\": \"sinewy-invaders-hiscore\", \"ver"):
        foreign.write_text(content)  # ours, though empty, newer or damaged: replaced
        save_hiscore(foreign, 500)
        assert load_hiscore(foreign) == 500
    dangling = tmp_path / "gone.json"
    dangling.symlink_to(tmp_path / "nowhere" / "file")
    with pytest.raises(FileExistsError, match="is a symbolic link"):
        save_hiscore(dangling, 1)
    assert not (tmp_path / "nowhere").exists()


def test_write_atomic_without_following_replaces_the_link_not_its_target(tmp_path) -> None:
    from sinewy.core.fileio import write_atomic

    target = tmp_path / "target"
    target.write_text("kept")
    link = tmp_path / "link"
    link.symlink_to(target)
    write_atomic(link, "new", follow_symlinks=False)
    assert target.read_text() == "kept" and not link.is_symlink() and link.read_text() == "new"


def test_a_failed_write_leaves_the_old_file(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "hiscore.json"
    save_hiscore(path, 100)

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        save_hiscore(path, 200)
    assert load_hiscore(path) == 100
    assert [p.name for p in tmp_path.iterdir()] == ["hiscore.json"]


@pytest.mark.gl
def test_the_game_keeps_the_hi_score_between_runs(invaders, hiscore: Path) -> None:
    save_hiscore(hiscore, 30)
    app, keys = playing(invaders)
    game = app.resource(Game)
    assert game.hi_score == 30
    game.add_points(20)  # below the hi-score: not written
    app.shutdown()
    assert load_hiscore(hiscore) == 30
    app = invaders(keys)
    start_game(app, keys)
    game = app.resource(Game)
    game.add_points(50)
    assert game.hi_score == 50
    app.shutdown()
    assert load_hiscore(hiscore) == 50
    app = invaders(None)
    app.update()
    assert app.resource(Game).hi_score == 50


@pytest.mark.gl
def test_a_damaged_file_of_ours_is_replaced_by_the_next_hi_score(invaders, hiscore: Path,
                                                                 caplog) -> None:
    hiscore.parent.mkdir(parents=True)
    hiscore.write_text('{"format": "sinewy-invaders-hiscore", "version": 1, "hi_')  # cut
    keys = Keys()
    with caplog.at_level(logging.WARNING, logger="sinewy.invaders"):
        app = invaders(keys)
        start_game(app, keys)
    [record] = [r for r in caplog.records if r.name == "sinewy.invaders"]
    assert "is not JSON" in record.getMessage() and str(hiscore) in record.getMessage()
    assert app.resource(Game).hi_score == 0
    app.resource(Game).add_points(10)
    app.shutdown()
    assert load_hiscore(hiscore) == 10


@pytest.mark.gl
def test_an_unwritable_file_is_a_warning_not_a_crash(invaders, tmp_path: Path, monkeypatch,
                                                     caplog) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("")  # the hi-score's folder would have to be this file: no one can
    monkeypatch.setenv("INVADERS_HISCORE", str(blocker / "hiscore.json"))
    app, _ = playing(invaders)
    app.resource(Game).add_points(10)
    with caplog.at_level(logging.WARNING, logger="sinewy.invaders"):
        app.shutdown()
    message = caplog.records[-1].getMessage()
    assert "cannot write the hi-score file" in message and str(blocker) in message
