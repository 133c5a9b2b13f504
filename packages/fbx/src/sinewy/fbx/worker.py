"""Run native-reader work in a child interpreter, so a crash or a leak never reaches the caller.

The child is a fresh ``python`` (spawned with ``subprocess``, not forked, and unlike
``multiprocessing``'s spawn it never re-imports the caller's ``__main__``, so unguarded scripts,
console scripts and Dask workers can all call it). Tasks and results travel pickled over a socket
pair. ``run_isolated`` uses one child per task (the rule for ufbx 0.0.5, whose scenes are never
freed); ``IsolatedWorker`` keeps one child for many small tasks and starts a fresh one whenever the
child dies, so each task is still isolated from the caller and a crash only costs a restart.
"""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import socket
import subprocess
import sys
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from .errors import FbxError

#: Address-space limit of a reader child, in bytes.
MEMORY_LIMIT = 8 << 30

_BOOT = (
    "import sys; sys.path[:0] = sys.argv[2:]; "
    "from sinewy.fbx.worker import _child_main; _child_main(int(sys.argv[1]))"
)


def _describe_exit(code: int | None) -> str:
    if code is None:
        return "did not exit"
    if code < 0:
        try:
            return f"signal {-code}, {signal.Signals(-code).name}"
        except ValueError:
            return f"signal {-code}"
    return f"exit status {code}"


def _child_main(fd: int) -> None:
    """Entry point of the child interpreter: serve tasks on the inherited socket ``fd``.

    The child's address space is capped (``MEMORY_LIMIT``) so that a corrupt size field makes
    the reader fail instead of exhausting the machine."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    _serve(Connection(fd))


def _serve(conn: Connection) -> None:
    """Child loop: receive (fn, args), send ("ok", result) or ("error", message) until None."""
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        fn, args = task
        try:
            reply = ("ok", fn(*args))
        except FbxError as error:
            reply = ("error", str(error))
        except Exception as error:  # a reader failure of any kind becomes one line
            detail = str(error).strip().splitlines()
            frames = traceback.extract_tb(error.__traceback__)
            where = next((f for f in reversed(frames) if "sinewy" in f.filename), frames[-1])
            reply = ("error", f"{type(error).__name__}: {detail[0] if detail else ''} "
                              f"(at {where.name}:{where.lineno})")
        conn.send(reply)


class IsolatedWorker:
    """A child process that runs picklable ``fn(*args)`` calls; restarted after it dies.

    ``call`` raises ``FbxError`` naming ``label`` when the task raised, the child crashed
    (signal), or it ran past ``timeout`` seconds (the child is then killed).
    """

    def __init__(self) -> None:
        self._process: Any = None
        self._conn: Connection | None = None
        self.starts = 0  # children started so far (more than one: a child died)

    def _start(self) -> None:
        parent, child = socket.socketpair()
        fd = child.fileno()
        path = [p for p in sys.path if p]
        self._process = subprocess.Popen(
            [sys.executable, "-c", _BOOT, str(fd), *path],
            pass_fds=(fd,), stdin=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env={**{k: v for k, v in os.environ.items() if k != "PYTHONFAULTHANDLER"},
                 "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        )
        child.close()
        self._conn = Connection(parent.detach())
        self.starts += 1

    def _alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def _discard(self) -> int | None:
        process, self._process = self._process, None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if process is None:
            return None
        try:
            return process.wait(1.0)
        except subprocess.TimeoutExpired:
            process.kill()
            return process.wait()

    def call(self, fn: Callable[..., Any], *args: Any, label: str, timeout: float = 120.0) -> Any:
        """Run ``fn(*args)`` in the child and return its result."""
        if not self._alive():
            self._discard()
            self._start()
        assert self._conn is not None
        try:
            self._conn.send((fn, args))
            if not self._conn.poll(timeout):
                self._process.kill()
                self._discard()
                raise FbxError(f"{label}: reader timed out after {timeout:g} s")
            status, value = self._conn.recv()
        except (EOFError, BrokenPipeError, ConnectionResetError):
            code = self._discard()
            raise FbxError(f"{label}: reader crashed ({_describe_exit(code)})") from None
        if status == "error":
            raise FbxError(f"{label}: {value}")
        return value

    def close(self) -> None:
        """Stop the child (politely, then by force)."""
        if self._conn is not None and self._alive():
            with contextlib.suppress(OSError):
                self._conn.send(None)
        self._discard()

    def __enter__(self) -> IsolatedWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_isolated(fn: Callable[..., Any], *args: Any, label: str, timeout: float = 120.0) -> Any:
    """Run ``fn(*args)`` in a fresh spawned child (one task per child) and return its result."""
    with IsolatedWorker() as worker:
        return worker.call(fn, *args, label=label, timeout=timeout)
