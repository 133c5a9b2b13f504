"""Reader children: they die with their parent, and they respect the address-space limits of
the process that starts them (checked on real processes and real rlimits)."""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from sinewy.offline.errors import ConvertError
from sinewy.offline.worker import _BOOT, MEMORY_LIMIT, IsolatedWorker

GiB = 1 << 30
INFINITY = resource.RLIM_INFINITY


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}


def gone(pid: int, within: float) -> bool:
    """Whether process ``pid`` has ended (or is a zombie nobody reaped yet) within ``within`` s."""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError):
            return True
        if state in ("Z", "X"):
            return True
        time.sleep(0.05)
    return False


PARENT = textwrap.dedent("""
    import sys
    from sinewy.offline.worker import IsolatedWorker
    worker = IsolatedWorker()
    worker.call(len, "", label="warm-up")
    print(worker.pid, flush=True)
    # A long call that holds the GIL in C, like a native reader on a pathological file.
    worker.call(sum, range(10 ** 12), label="busy", timeout=600)
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_busy_child_dies_when_its_parent_is_killed() -> None:
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True,
                              env=_env())
    child = int(parent.stdout.readline())
    try:
        time.sleep(0.3)  # the child is inside sum() now
        assert not gone(child, 0.0)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        assert gone(child, 3.0), "the reader child ran on as an orphan"
    finally:
        parent.kill()
        parent.wait()
        with contextlib.suppress(ProcessLookupError):
            os.kill(child, signal.SIGKILL)


def test_the_child_ends_when_the_parent_end_of_its_pipe_closes() -> None:
    """The portable watch: a child whose parent's pipe end closes exits even while idle in
    its own task loop (here the parent lives on, so only the pipe tells the child)."""
    import socket

    ours, theirs = socket.socketpair()
    watch, held = os.pipe()
    child = subprocess.Popen([sys.executable, "-c", _BOOT, str(theirs.fileno()), str(watch), "0",
                              *[p for p in sys.path if p]], pass_fds=(theirs.fileno(), watch))
    theirs.close()
    os.close(watch)
    try:
        time.sleep(0.5)
        assert child.poll() is None
        os.close(held)
        assert child.wait(5) == 1
    finally:
        child.kill()
        child.wait()
        ours.close()


LIMITS = textwrap.dedent("""
    import json, resource, sys
    from sinewy.offline.worker import IsolatedWorker
    with IsolatedWorker() as worker:
        print(json.dumps(worker.call(resource.getrlimit, resource.RLIMIT_AS, label="limits")))
        # and a real read of a file under those limits
        from sinewy.fbx.adapter import read_scene
        print(len(read_scene(sys.argv[1], worker=worker).meshes))
""")


@pytest.mark.parametrize(("soft", "hard", "expected"), [
    (INFINITY, INFINITY, (MEMORY_LIMIT, INFINITY)),  # no limit: the child caps itself at 8 GiB
    (6 * GiB, 6 * GiB, (6 * GiB, 6 * GiB)),  # ulimit -v: a lower hard limit, not "crashed"
    (4 * GiB, 6 * GiB, (4 * GiB, 6 * GiB)),
    (5 * GiB, INFINITY, (5 * GiB, INFINITY)),  # a lower soft limit: never raised
    (16 * GiB, INFINITY, (MEMORY_LIMIT, INFINITY)),  # a higher one: lowered to the cap
])
def test_the_child_respects_the_parent_address_space_limits(
        fbx_dir: Path, soft: int, hard: int, expected: tuple[int, int]) -> None:
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))

    run = subprocess.run([sys.executable, "-c", LIMITS, str(fbx_dir / "assimp/box.fbx")],
                         preexec_fn=limit, capture_output=True, text=True, env=_env(), timeout=60)
    assert run.returncode == 0, run.stderr
    limits, meshes = run.stdout.splitlines()
    assert tuple(json.loads(limits)) == expected
    assert meshes == "1"


def test_a_failed_setrlimit_is_reported(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the cap cannot be set (planted here: a ``resource`` module early on the path the
    child is given, whose setrlimit refuses), every task fails with that reason instead of
    running uncapped or dying as exit status 1."""
    (tmp_path / "resource.py").write_text(
        "import importlib, sys\n"
        f"sys.path.remove({str(tmp_path)!r})\n"
        "del sys.modules['resource']\n"
        "real = importlib.import_module('resource')\n"
        "def refuse(*args):\n"
        "    raise PermissionError(1, 'Operation not permitted')\n"
        "real.setrlimit = refuse\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with IsolatedWorker() as worker, pytest.raises(ConvertError) as error:
        worker.call(len, "", label="hero.fbx")
    assert str(error.value) == (
        "hero.fbx: cannot cap the child's address space at 8 GiB (setrlimit RLIMIT_AS: "
        "[Errno 1] Operation not permitted); refusing to run without the cap")
    with IsolatedWorker(memory_limit=None) as uncapped:  # a child that needs no cap runs
        assert uncapped.call(len, "abc", label="x") == 3


def test_a_reader_child_never_imports_code_from_the_current_folder(tmp_path, monkeypatch) -> None:
    """An unpacked asset pack holding ``sinewy/__init__.py`` (sinewy is a namespace package, so
    a regular package on the path wins) must not run when a converter child starts there."""
    planted = tmp_path / "sinewy"
    planted.mkdir()
    marker = tmp_path / "ran"
    (planted / "__init__.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    monkeypatch.chdir(tmp_path)
    with IsolatedWorker() as worker:
        assert worker.call(len, "abc", label="planted") == 3
    assert not marker.exists()
