"""Files a user gives ``sinewy run games/invaders`` (key bindings, ``--input-actions``, a
replay): a bad one ends the run with one line naming it, never a traceback; an odd but valid
one (a BOM, an unbound action) plays."""

from __future__ import annotations

from pathlib import Path

import pytest
from sinewy.core.cli import main

GAME = str(Path(__file__).resolve().parents[2] / "games" / "invaders")
pytestmark = pytest.mark.gl


def run(capsys, *args: str) -> tuple[int, str]:
    code = main(["run", GAME, "--headless", "--size", "56x64", *args])
    return code, capsys.readouterr().err


def user_keys(hiscore: Path, content: bytes) -> Path:
    path = hiscore.parent.parent / "config" / "sinewy-invaders" / "keys.toml"
    path.parent.mkdir(parents=True)
    path.write_bytes(content)
    return path


@pytest.mark.parametrize(("content", "says"), [
    (b"actions = [\n", "not valid TOML: Invalid value"),
    (b"[actions]\nfier = [\"x\"]\n", "unknown action 'fier'; did you mean 'fire'?"),
    (b"[actions]\nfire = [\"hyperspace\"]\n", "hyperspace"),
    (b"[actions]\nfire = " + b"[" * 2000 + b"]" * 2000 + b"\n", "nested too deeply"),
    (b"\xff\xfe[actions]\n", "not UTF-8 text"),
])
def test_bad_user_keys_end_the_run_with_one_line(headless, hiscore: Path, capsys,
                                                 content: bytes, says: str) -> None:
    path = user_keys(hiscore, content)
    code, err = run(capsys, "--frames", "3")
    [line] = [line for line in err.splitlines() if line.startswith("sinewy: error:")]
    assert code == 2 and f"{path}" in line and says in line, err
    assert "Traceback" not in err


@pytest.mark.parametrize(("content", "says"), [
    (b"actions = [\n", "not valid TOML"),
    (b"[actions]\nfier = [\"x\"]\n", "unknown action 'fier'; did you mean 'fire'?"),
])
def test_a_bad_input_actions_file_ends_the_run_with_one_line(headless, hiscore: Path, capsys,
                                                             tmp_path, content, says) -> None:
    (tmp_path / "mine.toml").write_bytes(content)
    code, err = run(capsys, "--frames", "3", "--input-actions", str(tmp_path / "mine.toml"))
    errors = [line for line in err.splitlines() if line.startswith("sinewy: error:")]
    assert code == 2 and len(errors) == 1 and "mine.toml" in errors[0] and says in errors[0]
    assert "Traceback" not in err


def test_a_bom_and_an_unbound_fire_play(headless, hiscore: Path, capsys) -> None:
    """Unbinding fire leaves the computer player unable to start a game: it stays on the
    title, pressing nothing, for as long as the run lasts."""
    user_keys(hiscore, b"\xef\xbb\xbf[actions]\nfire = []\n")
    code, err = run(capsys, "--frames", "200")
    assert code == 0, err
    assert "Traceback" not in err


def test_a_replay_with_an_impossible_clock_is_one_line(headless, hiscore: Path, capsys,
                                                       tmp_path) -> None:
    replay = tmp_path / "r.jsonl"
    for body, says in (
        ('{"format": "sinewy-input", "version": 1, "frames": 5}\n{"frame": 0, "dt": 1e308}\n',
         "field 'dt' must be a number of seconds from 0 to 86400"),
        ('{"format": "sinewy-input", "version": 1, "frames": 1000000000000000}\n',
         "header field 'frames' must be an integer from 0 to 2000000"),
    ):
        replay.write_text(body)
        code, err = run(capsys, "--replay-input", str(replay))
        errors = [line for line in err.splitlines() if line.startswith("sinewy: error:")]
        assert code == 2 and len(errors) == 1 and says in errors[0], err
