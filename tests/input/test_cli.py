"""``sinewy run`` with the input options, on the example game: script, record, replay."""

from __future__ import annotations

import re
from pathlib import Path

from sinewy.core.cli import main

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "input_replay.py"
SCRIPT = """{"format": "sinewy-input", "version": 1}
{"frame": 3, "press": "d"}
{"frame": 10, "press": "space"}
{"frame": 11, "release": "space"}
{"frame": 20, "press": "w"}
{"frame": 25, "release": "d"}
{"frame": 31, "release": "w"}
{"frame": 33, "press": "mouse_left"}
{"frame": 33, "release": "mouse_left"}
"""


def run(capsys, *options: str) -> tuple[int, str, str]:
    status = main(["run", str(EXAMPLE), "--headless", "--plugins", "input", *options])
    out, err = capsys.readouterr()
    return status, out, err


def test_script_record_and_replay_print_the_same_game(tmp_path, capsys):
    script = tmp_path / "script.jsonl"
    script.write_text(SCRIPT)
    record = tmp_path / "session.jsonl"
    status, scripted, err = run(
        capsys, "--frames", "40", "--input-script", str(script), "--record-input", str(record)
    )
    assert status == 0, err
    assert re.fullmatch(
        r"input_replay: 40 frames, player at \(1\.4667, 0\.7333\), 2 jumps, digest \w{16}\n",
        scripted,
    ), scripted
    status, replayed, err = run(capsys, "--replay-input", str(record))
    assert status == 0, err
    assert replayed == scripted


def test_action_file_overrides_the_game_defaults(tmp_path, capsys):
    script = tmp_path / "script.jsonl"
    script.write_text(SCRIPT)
    keys = tmp_path / "keys.toml"
    keys.write_text('[actions]\nright = "w"\nup = "d"\n')
    status, out, err = run(
        capsys, "--frames", "40", "--input-script", str(script), "--input-actions", str(keys)
    )
    assert status == 0, err
    assert "player at (0.7333, 1.4667)" in out


def test_bad_input_files_are_one_line_errors(tmp_path, capsys):
    keys = tmp_path / "keys.toml"
    keys.write_text('[actions]\nfire = "spcae"\n')
    status, _, err = run(capsys, "--frames", "1", "--input-actions", str(keys))
    assert status == 2
    assert re.search(r"keys\.toml: action 'fire': unknown key or button 'spcae'", err), err
    assert "Traceback" not in err

    replay = tmp_path / "session.jsonl"
    replay.write_text('{"format": "sinewy-input", "version": 7}\n')
    status, _, err = run(capsys, "--replay-input", str(replay))
    assert status == 2
    assert re.search(r"session\.jsonl:1: format version 7 not supported", err), err


def test_replaying_a_script_without_a_frame_count_is_refused_not_endless(tmp_path, capsys):
    # a replay stops after the recorded frames; a hand-written script has no count, so a
    # headless replay of it would never stop
    script = tmp_path / "script.jsonl"
    script.write_text(SCRIPT)
    status, _, err = run(capsys, "--replay-input", str(script))
    assert status == 2
    assert re.search(r"script\.jsonl: .*header.*'frames'.*--input-script", err), err


def test_a_record_target_that_cannot_be_written_fails_before_the_session(tmp_path, capsys):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("in the way")
    for target, problem in (
        (tmp_path / "folder", "is a folder"),
        (tmp_path / "file" / "x.jsonl", "is not a folder"),
        (tmp_path / "missing" / "x.jsonl", "does not exist"),
    ):
        status, out, err = run(capsys, "--frames", "2", "--record-input", str(target))
        assert status == 2 and out == "", out
        assert f"{target}: cannot record input there" in err and problem in err, err
