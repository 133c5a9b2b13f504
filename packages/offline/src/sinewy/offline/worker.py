"""Run native-reader work in a child interpreter, so a crash or a leak never reaches the caller.

The child is a fresh ``python`` (spawned with ``subprocess``, not forked, and unlike
``multiprocessing``'s spawn it never re-imports the caller's ``__main__``, so unguarded scripts,
console scripts and Dask workers can all call it). Tasks and results travel pickled over a socket
pair. ``run_isolated`` uses one child per task (the rule for ufbx 0.0.5, whose scenes are never
freed); ``IsolatedWorker`` keeps one child for many small tasks and starts a fresh one whenever the
child dies, so each task is still isolated from the caller and a crash only costs a restart.

A child never outlives its parent: on Linux the kernel kills it when the thread that started it
ends (``PR_SET_PDEATHSIG``), also while native code holds the GIL; everywhere a thread of the
child ends it when the parent's end of a pipe closes.

The child runs isolated (``python -I``): the current folder (an unpacked asset pack, say) is not
on its path, nor are ``PYTHON*`` variables or the user's site folder; it gets the parent's
``sys.path`` explicitly instead.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import resource
import signal
import socket
import subprocess
import sys
import threading
import traceback
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from .errors import ConvertError

#: Address-space limit of a reader child, in bytes (a lower limit already in force is kept).
MEMORY_LIMIT = 8 << 30
#: Seconds a batch task may take on a worker (``--timeout``).
TASK_TIMEOUT = 600.0
_PR_SET_PDEATHSIG = 1

_BOOT = (
    "import sys; sys.path[:0] = sys.argv[4:]; "
    "from sinewy.offline.worker import _child_main; "
    "_child_main(int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))"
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


def _child_main(fd: int, watch: int, memory_limit: int) -> None:
    """Entry point of the child interpreter: serve tasks on the inherited socket ``fd``.

    The child dies with its parent (``watch``: the read end of a pipe the parent holds open) and
    caps its address space (``memory_limit`` bytes, 0: no cap) so that a corrupt size field makes
    the reader fail instead of exhausting the machine."""
    _die_with_parent(watch)
    _serve(Connection(fd), _cap_address_space(memory_limit) if memory_limit else None)


def _die_with_parent(watch: int) -> None:
    """End this process when its parent does: at once by the kernel's parent-death signal
    (Linux), and by a thread that exits when the parent's end of the ``watch`` pipe closes."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)

    def exit_on_eof() -> None:
        while os.read(watch, 1):
            pass
        os._exit(1)

    threading.Thread(target=exit_on_eof, name="parent-watch", daemon=True).start()


def _cap_address_space(limit: int) -> str | None:
    """Lower the soft address-space limit to ``limit`` bytes, keeping a lower limit already in
    force (soft or hard; the hard limit is never changed). Returns why it failed, if it did."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    capped = min(value for value in (limit, soft, hard) if value != resource.RLIM_INFINITY)
    if capped == soft:
        return None
    try:
        resource.setrlimit(resource.RLIMIT_AS, (capped, hard))
    except (OSError, ValueError) as error:
        return (f"cannot cap the child's address space at {capped / (1 << 30):g} GiB "
                f"(setrlimit RLIMIT_AS: {error}); refusing to run without the cap")
    return None


def _serve(conn: Connection, refusal: str | None = None) -> None:
    """Child loop: receive (fn, args), send ("ok", result) or ("error", message) until None.
    With a ``refusal`` every task is answered with that error."""
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        fn, args = task
        try:
            if refusal:
                raise ConvertError(refusal)
            reply = ("ok", fn(*args))
        except ConvertError as error:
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

    ``call`` raises ``ConvertError`` naming ``label`` when the task raised, the child crashed
    (signal), or it ran past ``timeout`` seconds (the child is then killed). ``what`` names the
    child in those messages; ``memory_limit`` caps its address space (bytes; None: no cap).
    On Linux the child dies with the thread that started it (the first ``call``, or the first
    after a crash): keep a worker in the thread that uses it.
    """

    def __init__(self, what: str = "reader", memory_limit: int | None = MEMORY_LIMIT) -> None:
        self.what = what
        self.memory_limit = memory_limit
        self._process: Any = None
        self._conn: Connection | None = None
        self._watch: int | None = None  # the parent's end of the pipe the child watches
        self.starts = 0  # children started so far (more than one: a child died)

    def _start(self) -> None:
        parent, child = socket.socketpair()
        watch, self._watch = os.pipe()
        fd = child.fileno()
        path = [p for p in sys.path if p]  # the parent's own path: the child runs -I, isolated
        self._process = subprocess.Popen(
            [sys.executable, "-I", "-c", _BOOT, str(fd), str(watch), str(self.memory_limit or 0),
             *path],
            pass_fds=(fd, watch), stdin=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env={**{k: v for k, v in os.environ.items() if k != "PYTHONFAULTHANDLER"},
                 "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        )
        child.close()
        os.close(watch)
        self._conn = Connection(parent.detach())
        self.starts += 1

    @property
    def pid(self) -> int | None:
        """The process id of the running child, if any."""
        return self._process.pid if self._alive() else None

    def _alive(self) -> bool:
        return self._process is not None and self._process.poll() is None

    def _discard(self, patience: float = 1.0) -> int | None:
        process, self._process = self._process, None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        code = None
        if process is not None:
            try:
                code = process.wait(patience)
            except subprocess.TimeoutExpired:
                process.kill()
                code = process.wait()
        if self._watch is not None:
            os.close(self._watch)
            self._watch = None
        return code

    def call(self, fn: Callable[..., Any], *args: Any, label: str, timeout: float = 120.0) -> Any:
        """Run ``fn(*args)`` in the child and return its result."""
        if not self._alive():
            self._discard()
            self._start()
        assert self._conn is not None
        try:
            self._conn.send((fn, args))
            if not self._conn.poll(timeout):
                self._discard(patience=0.0)
                raise ConvertError(f"{label}: {self.what} timed out after {timeout:g} s")
            status, value = self._conn.recv()
        except (EOFError, BrokenPipeError, ConnectionResetError):
            code = self._discard()
            raise ConvertError(f"{label}: {self.what} crashed ({_describe_exit(code)})") from None
        if status == "error":
            raise ConvertError(f"{label}: {value}")
        return value

    def kill(self) -> None:
        """Kill the child now, from any thread: a ``call`` under way fails as a crash."""
        process = self._process
        if process is not None:
            with contextlib.suppress(OSError):
                process.kill()

    def close(self) -> None:
        """Stop the child (politely, then by force)."""
        if self._conn is not None and self._alive():
            with contextlib.suppress(OSError):
                self._conn.send(None)
        self._discard()

    def __enter__(self) -> IsolatedWorker:
        return self

    def __exit__(self, error: type[BaseException] | None, *rest: object) -> None:
        if error is not None:  # interrupted or failed: no time for a polite stop
            self.kill()
        self.close()


def run_isolated(fn: Callable[..., Any], *args: Any, label: str, timeout: float = 120.0) -> Any:
    """Run ``fn(*args)`` in a fresh spawned child (one task per child) and return its result."""
    with IsolatedWorker() as worker:
        return worker.call(fn, *args, label=label, timeout=timeout)
