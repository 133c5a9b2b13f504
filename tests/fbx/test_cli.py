"""The sinewy-fbx command line: output, and every error as one line with a non-zero exit."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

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


def _processes_marked(mark: str) -> list[int]:
    """Live processes (zombies aside) whose environment holds ``SINEWY_TEST_MARK=mark``."""
    import os

    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            marked = f"SINEWY_TEST_MARK={mark}".encode() in (entry / "environ").read_bytes()
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if marked and state not in ("Z", "X") and int(entry.name) != os.getpid():
            found.append(int(entry.name))
    return found


def _start_batch(fbx_dir: Path, tmp_path: Path, copies: int = 8, sigint=None
                 ) -> tuple[Any, Path, str]:
    """``sinewy-fbx convert LIBRARY -o OUT -j 2`` on copies of a character, in its own
    session (so that a signal can go to its whole process group, as Ctrl-C does), once the
    first output is written. SIGINT is ``sigint`` in the child (default: SIG_DFL, as in a
    terminal's foreground job, whatever this process inherited: ``make test &`` ignores it)."""
    import shutil
    import signal
    import time
    import uuid

    library, out = tmp_path / "library", tmp_path / "out"
    library.mkdir()
    for i in range(copies):
        shutil.copy(fbx_dir / KENNEY, library / f"hero{i}.fbx")
    mark = uuid.uuid4().hex
    batch = subprocess.Popen(
        [sys.executable, "-c", "import sys; from sinewy.fbx.cli import main; "
         "sys.exit(main(sys.argv[1:]))", "convert", str(library), "-o", str(out), "-j", "2"],
        stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL if sigint is None
                                         else sigint),
        env={**_env(), "SINEWY_TEST_MARK": mark})
    deadline = time.monotonic() + 300
    while not list(out.glob("*.snw")) and time.monotonic() < deadline and batch.poll() is None:
        time.sleep(0.05)
    assert batch.poll() is None, "the batch ended before it could be interrupted"
    assert len(_processes_marked(mark)) >= 3  # the client and its two worker processes
    return batch, out, mark


def _outputs(out: Path) -> set[str]:
    return {p.name for p in out.iterdir()}


@pytest.mark.parametrize("group", [True, False], ids=["ctrl-c", "sigint-to-the-client"])
def test_an_interrupted_batch_stops_at_once_and_writes_nothing_more(
        fbx_dir: Path, tmp_path: Path, group: bool) -> None:
    import os
    import signal
    import time

    batch, out, mark = _start_batch(fbx_dir, tmp_path)
    before = _outputs(out)
    sent = time.monotonic()
    if group:
        os.killpg(batch.pid, signal.SIGINT)
    else:
        batch.send_signal(signal.SIGINT)
    try:
        stderr = batch.communicate(timeout=30)[1]
    finally:
        batch.kill()
    stopped = time.monotonic() - sent
    assert batch.returncode == 130 and stderr.splitlines()[-1] == "error: interrupted", stderr
    assert "Traceback" not in stderr
    assert stopped < 10, f"took {stopped:.1f} s to stop"
    at_exit = _outputs(out)
    assert len(at_exit - before) <= 1, "outputs written after the interrupt"
    assert all(name.endswith(".snw") for name in at_exit), "a temporary file was left"
    time.sleep(2)
    assert _outputs(out) == at_exit and len(at_exit) < 8
    assert _processes_marked(mark) == [], "a worker or reader ran on"


def test_a_batch_that_ignores_sigint_finishes_its_work(fbx_dir: Path, tmp_path: Path) -> None:
    """A background job (``sinewy-fbx convert ... &``) inherits SIGINT ignored: Ctrl-C at the
    terminal is not for it, so it converts every file and exits 0, as does each worker."""
    import os
    import signal

    batch, out, mark = _start_batch(fbx_dir, tmp_path, copies=3, sigint=signal.SIG_IGN)
    os.killpg(batch.pid, signal.SIGINT)
    try:
        stderr = batch.communicate(timeout=300)[1]
    finally:
        batch.kill()
    assert batch.returncode == 0 and "interrupted" not in stderr, stderr
    assert _outputs(out) == {f"hero{i}.snw" for i in range(3)}
    assert _processes_marked(mark) == []


def test_a_killed_batch_leaves_no_worker_or_reader_behind(fbx_dir: Path, tmp_path: Path) -> None:
    import signal
    import time

    batch, _, mark = _start_batch(fbx_dir, tmp_path)
    batch.send_signal(signal.SIGKILL)  # the client only: its children must follow it
    batch.wait(30)
    deadline = time.monotonic() + 10
    while _processes_marked(mark) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _processes_marked(mark) == [], "an orphan ran on"


BLOCK_DASK = """
import sys
from importlib.abc import MetaPathFinder

class NoDask(MetaPathFinder):  # sinewy-fbx installed without its [dask] extra
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("dask", "distributed"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, NoDask())
from sinewy.fbx.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_scheduler_without_the_dask_extra_is_one_line(fbx_dir: Path, tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-c", BLOCK_DASK, "convert", str(fbx_dir / CUBE),
                          str(fbx_dir / KENNEY), "-o", str(tmp_path / "out"), "--scheduler",
                          "tcp://127.0.0.1:8786"], capture_output=True, text=True, timeout=120,
                         env=_env())
    assert run.returncode == 1
    assert run.stderr == (
        "error: --scheduler needs Dask, which is not installed (No module named 'distributed'): "
        "install sinewy-offline with its [dask] extra: pip install 'sinewy-offline[dask]'\n")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["0", "-5", "nan", "inf"])
def test_timeout_must_be_positive_seconds(fbx_dir: Path, tmp_path: Path,
                                          capsys: pytest.CaptureFixture, value: str) -> None:
    out = tmp_path / "out"
    assert main(["convert", str(fbx_dir / CUBE), str(fbx_dir / KENNEY), "-o", str(out), "-j",
                 "2", "--timeout", value]) == 1
    assert _one_error_line(capsys) == (f"error: --timeout {float(value)}: expected seconds > 0 "
                                       "(per file on a worker)\n")
    assert not out.exists()
