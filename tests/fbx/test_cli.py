"""The sinewy-fbx command line: output, and every error as one line with a non-zero exit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from sinewy.fbx.cli import main

KENNEY = "ufbx/maya_kenney_character_7700_binary.fbx"


def test_convert_with_report(fbx_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "k.snw"
    assert main(["convert", str(fbx_dir / KENNEY), "-o", str(out), "--report"]) == 0
    text = capsys.readouterr().out
    assert out.is_file()
    assert "vertex de-duplication: 3256 corners -> 1029 vertices" in text
    assert "final size" in text
    assert main(["convert", str(fbx_dir / KENNEY), "-o", str(out), "--report"]) == 0
    assert "cache hit" in capsys.readouterr().out


@pytest.mark.parametrize("value", ["0", "9"])
def test_influences_out_of_range_is_one_line(fbx_dir: Path, tmp_path: Path,
                                             capsys: pytest.CaptureFixture, value: str) -> None:
    out = tmp_path / "k.snw"
    assert main(["convert", str(fbx_dir / KENNEY), "-o", str(out), "--influences", value]) == 1
    err = capsys.readouterr().err
    assert err == (f"error: --influences {value}: expected a whole number 1..8 "
                   "(skin influences kept per vertex)\n")
    assert not out.exists()


def test_influences_8_with_report(fbx_dir: Path, tmp_path: Path,
                                  capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "b.snw"
    barbarian = fbx_dir / "ufbx/blender_293_barbarian_7400_binary.fbx"
    assert main(["convert", str(barbarian), "-o", str(out), "--report"]) == 0
    text = capsys.readouterr().out
    assert "mesh 'body': 14 of 3266 vertices lost influences, error 17." in text
    assert "--influences 5 keeps every influence" in text
    assert main(["convert", str(barbarian), "-o", str(out), "--influences", "8",
                 "--report"]) == 0
    text = capsys.readouterr().out
    assert "top-8 weights: up to 5 influences per vertex, stored 4 and 8 per vertex" in text
    assert "lost influences" not in text


def test_info(fbx_dir: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["info", str(fbx_dir / KENNEY)]) == 0
    text = capsys.readouterr().out
    assert "FBX 7700 binary" in text and "58 bones, 45 skin clusters" in text
    assert "stack 'Take 001': 0..0.833333 s, 7038 keys" in text


@pytest.mark.parametrize(("content", "expected"), [
    (None, "no such file"),
    (b"hello", "not a readable FBX file: offset 0: expected"),
    (b"Kaydara FBX Binary  \x00\x1a\x00\xe8\x1c\x00\x00" + b"\x10" * 30,
     "not a readable FBX file: offset 27"),
])
@pytest.mark.parametrize("command", ["convert", "info"])
def test_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture, content: bytes | None,
                             expected: str, command: str) -> None:
    src = tmp_path / "in.fbx"
    if content is not None:
        src.write_bytes(content)
    argv = [command, str(src)] + (["-o", str(tmp_path / "o.snw")] if command == "convert" else [])
    assert main(argv) == 1
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert lines[0].startswith(f"error: {src}: ") and expected in lines[0]
    assert "Traceback" not in captured.err and len(lines) <= 2
    assert not (tmp_path / "o.snw").exists()


def test_console_script_crash_is_one_line(tmp_path: Path) -> None:
    """A real process: the console entry point, a reader that dies, no traceback."""
    src = tmp_path / "x.fbx"
    src.write_bytes(b"; FBX 7.5.0 project file\n{\n")
    run = subprocess.run([sys.executable, "-c", "import sys; from sinewy.fbx.cli import main; "
                          "sys.exit(main(sys.argv[1:]))", "info", str(src)],
                         capture_output=True, text=True, timeout=60, env=_env())
    assert run.returncode == 1
    assert run.stderr.count("\n") == 1 and run.stderr.startswith(f"error: {src}: ")


def _env() -> dict[str, str]:
    import os

    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}


CUBE = "ufbx/maya_cube_7100_binary.fbx"


def _one_error_line(capsys: pytest.CaptureFixture) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("jobs", ["0", "-2"])
def test_jobs_below_one_is_one_line(fbx_dir: Path, tmp_path: Path,
                                    capsys: pytest.CaptureFixture, jobs: str) -> None:
    out = tmp_path / "c.snw"
    assert main(["convert", str(fbx_dir / CUBE), "-o", str(out), "-j", jobs]) == 1
    assert _one_error_line(capsys) == (f"error: -j {jobs}: expected a whole number >= 1 "
                                       "(local worker processes)\n")
    assert not out.exists()


def test_same_input_twice_says_so(fbx_dir: Path, tmp_path: Path,
                                  capsys: pytest.CaptureFixture) -> None:
    src = fbx_dir / CUBE
    assert main(["convert", str(src), str(src), "-o", str(tmp_path / "out")]) == 1
    assert _one_error_line(capsys) == f"error: {src}: given twice\n"
    assert not (tmp_path / "out").exists()


def test_output_under_a_file_names_it(fbx_dir: Path, tmp_path: Path,
                                      capsys: pytest.CaptureFixture) -> None:
    blocker = tmp_path / "library"
    blocker.write_text("not a folder")
    assert main(["convert", str(fbx_dir / CUBE), "-o", str(blocker / "c.snw")]) == 1
    err = capsys.readouterr().err.splitlines()[0]
    assert err == (f"error: {fbx_dir / CUBE}: cannot write {blocker / 'c.snw'}: {blocker} is a "
                   "file, expected a folder")
    assert blocker.read_text() == "not a folder"


def test_bad_scheduler_address_is_one_line(fbx_dir: Path, tmp_path: Path,
                                           capsys: pytest.CaptureFixture) -> None:
    pytest.importorskip("distributed")
    assert main(["convert", str(fbx_dir / CUBE), "-o", str(tmp_path / "c.snw"), "--scheduler",
                 "nowhere"]) == 1
    err = _one_error_line(capsys)
    assert err.startswith("error: --scheduler nowhere: cannot connect: "), err
