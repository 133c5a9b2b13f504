"""Batches: source files and folders converted into a folder, each by the front-end its
extension names, with a cache, in local worker processes (``-j N``) or on a Dask cluster
(``--scheduler``).

Both ways make every output alike. This process, the client, pairs inputs with outputs, keeps
the outputs that are up to date (``output_problem``: an intact output of the same source bytes,
options and converter), reads each other input and hands its bytes to a worker, which converts
them in a scratch folder and sends the ``.snw`` bytes back. The client checks every reply the
same way before it writes it atomically, so garbage, a flipped byte, an empty reply or another
asset carrying the right key is that file's error, never an output. Only the client writes, so
an interrupt stops every write at once: Ctrl-C kills the local workers (their reader children
die with them), cancels the cluster's tasks and writes nothing more. A task that runs past
``timeout`` seconds fails its file; at most as many tasks as there are workers are in flight, so
the inputs in memory stay bounded too.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import queue
import reprlib
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from sinewy.core.fileio import write_atomic

from .cache import make_folder, output_problem, unwritable
from .convert import check_options
from .errors import ConvertError
from .frontends import Frontend, frontend_for, installed, suffixes
from .worker import TASK_TIMEOUT, IsolatedWorker

#: Longest error line taken from a worker's reply.
_ERROR_CHARS = 500

Progress = Callable[[Iterable[Any], int], Iterable[Any]]


@dataclass(frozen=True)
class Job:
    """One conversion of a batch, by the front-end named ``frontend`` (None: the one the
    extension of ``src`` names)."""

    src: str
    dst: str
    frontend: str | None = None

    def reader(self) -> Frontend:
        """The front-end that converts this job (where it is installed)."""
        if self.frontend is None:
            return frontend_for(self.src)
        if self.frontend not in installed():
            raise ConvertError(f"{self.src}: the {self.frontend} front-end is not installed here")
        return installed()[self.frontend]


def plan_jobs(inputs: Sequence[str | os.PathLike[str]], out: str | os.PathLike[str],
              frontends: Sequence[Frontend] | None = None) -> list[Job]:
    """Pair inputs with outputs, each with the front-end (among ``frontends``, default every
    installed one) its extension names: a folder's files of those extensions (recursively)
    mirror into ``out``; a single file goes to ``out`` itself when it ends in ``.snw``, else
    into the folder ``out``."""
    out = Path(out)
    readable = suffixes(frontends)
    jobs: list[Job] = []

    def paired(src: Path, dst: Path) -> Job:
        return Job(str(src), str(dst), frontend_for(src, frontends).name)

    for item in map(Path, inputs):
        if item.is_dir():
            found = sorted(p for p in item.rglob("*") if p.suffix.lower() in readable
                           and p.is_file())
            if not found:
                raise ConvertError(f"{item}: no {', '.join(readable)} files in this folder")
            jobs += [paired(p, out / p.relative_to(item).with_suffix(".snw")) for p in found]
        elif len(inputs) == 1 and out.suffix.lower() == ".snw":
            jobs.append(paired(item, out))
        else:
            jobs.append(paired(item, out / item.with_suffix(".snw").name))
    seen: dict[str, str] = {}
    for job in jobs:
        if job.dst in seen:
            if Path(seen[job.dst]).resolve() == Path(job.src).resolve():
                raise ConvertError(f"{job.src}: given twice")
            raise ConvertError(f"{job.src}: output {job.dst} would also be written from "
                               f"{seen[job.dst]}")
        seen[job.dst] = job.src
    return jobs


def run_job(job: Job, options: dict[str, Any]) -> dict[str, Any]:
    """Convert one job, catching its error: ``{"source", "output", "error"?, ...report}``.
    Any other exception (a converter bug) is also that file's error, so a batch goes on."""
    try:
        frontend = job.reader()
        return frontend.convert_file(job.src, job.dst, **frontend.accepted(
            {**options, "use_cache": True}))
    except ConvertError as error:
        return {"source": job.src, "output": job.dst, "error": str(error)}
    except Exception as error:
        return {"source": job.src, "output": job.dst,
                "error": f"{job.src}: internal error ({type(error).__name__}: {error}); "
                         "please report it with the file"}


def run_remote_job(job: Job, data: bytes, options: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    """On a worker, which need not see the client's files: convert the source ``data`` (the
    bytes of ``job.src``) in a scratch folder; returns the report and the ``.snw`` bytes (empty
    on error), with the job's own paths in both the report and any error, and the converter
    version of the worker's front-end."""
    with tempfile.TemporaryDirectory(prefix="sinewy-offline-") as scratch:
        src = Path(scratch) / Path(job.src).name
        src.write_bytes(data)
        dst = src.with_suffix(".snw")
        result = run_job(Job(str(src), str(dst), job.frontend), options)
        output = b"" if "error" in result else dst.read_bytes()
    text = json.dumps(result).replace(json.dumps(str(src))[1:-1], json.dumps(job.src)[1:-1])
    text = text.replace(json.dumps(str(dst))[1:-1], json.dumps(job.dst)[1:-1])
    try:
        version = job.reader().version
    except ConvertError as error:
        version = str(error)
    return {**json.loads(text), "converter_version": version}, output


# ---------------------------------------------------------------------------------- pools


class _Task(NamedTuple):
    index: int  # in the plan
    job: Job
    sha: str  # of the bytes sent


class _Failed(NamedTuple):
    message: str  # one line naming the file


class _LocalPool:
    """``jobs`` worker processes (``IsolatedWorker`` children), each fed by a thread here."""

    who = "worker process"

    def __init__(self, jobs: int, timeout: float) -> None:
        self.timeout = timeout
        self._todo: queue.Queue[tuple[_Task, bytes, dict[str, Any]] | None] = queue.Queue()
        self._done: queue.Queue[tuple[_Task, Any]] = queue.Queue()
        self._stopping = threading.Event()
        self._workers = [IsolatedWorker(self.who, memory_limit=None) for _ in range(jobs)]
        self._threads = [threading.Thread(target=self._serve, args=(worker,), daemon=True)
                         for worker in self._workers]
        for thread in self._threads:
            thread.start()

    def capacity(self) -> int:
        return len(self._workers)

    def submit(self, task: _Task, data: bytes, options: dict[str, Any]) -> None:
        self._todo.put((task, data, options))

    def next_done(self) -> tuple[_Task, Any]:
        return self._done.get()

    def _serve(self, worker: IsolatedWorker) -> None:
        # The child starts in this thread, so on Linux it dies with it (see IsolatedWorker).
        while (item := self._todo.get()) is not None and not self._stopping.is_set():
            task, data, options = item
            try:
                outcome = worker.call(run_remote_job, task.job, data, options,
                                      label=task.job.src, timeout=self.timeout)
            except ConvertError as error:  # crashed, timed out
                outcome = _Failed(str(error))
            self._done.put((task, outcome))
        worker.close()

    def close(self, interrupted: bool) -> None:
        if interrupted:
            self._stopping.set()
            with contextlib.suppress(queue.Empty):
                while True:
                    self._todo.get_nowait()
            for worker in self._workers:
                worker.kill()
        for _ in self._threads:
            self._todo.put(None)
        for thread in self._threads:
            thread.join(5.0)


class _Cluster:
    """Tasks on a Dask distributed cluster, each cancelled past its deadline."""

    who = "cluster worker"

    def __init__(self, scheduler: str, timeout: float) -> None:
        try:
            import distributed
        except ImportError as error:
            raise ConvertError(f"--scheduler needs Dask, which is not installed ({error}): "
                               "install sinewy-offline with its [dask] extra: pip install "
                               "'sinewy-offline[dask]'") from None
        self._distributed = distributed
        try:
            self.client = distributed.Client(scheduler)
        except (OSError, ValueError, TypeError) as error:
            raise ConvertError(f"--scheduler {scheduler}: cannot connect: {error}") from None
        self.timeout = timeout
        self._running: dict[Any, tuple[_Task, float]] = {}  # future: task, deadline

    def capacity(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, task: _Task, data: bytes, options: dict[str, Any]) -> None:
        future = self.client.submit(run_remote_job, task.job, data, options, pure=False)
        self._running[future] = (task, time.monotonic() + self.timeout)

    def next_done(self) -> tuple[_Task, Any]:
        while True:
            soonest = min(deadline for _, deadline in self._running.values())
            try:
                done = self._distributed.wait(list(self._running), return_when="FIRST_COMPLETED",
                                              timeout=max(0.0, soonest - time.monotonic())).done
            except TimeoutError:
                done = set()
            for future in done:
                task, _ = self._running.pop(future)
                try:
                    return task, future.result()
                except Exception as error:  # the task died on the cluster (worker lost, ...)
                    return task, _Failed(f"{task.job.src}: cluster task failed: "
                                         f"{type(error).__name__}: {error}")
            for future, (task, deadline) in list(self._running.items()):
                if deadline <= time.monotonic():
                    del self._running[future]
                    future.cancel()
                    return task, _Failed(f"{task.job.src}: cluster task timed out after "
                                         f"{self.timeout:g} s (cancelled)")

    def close(self, interrupted: bool) -> None:
        if interrupted and self._running:
            with contextlib.suppress(Exception):
                self.client.cancel(list(self._running))
        self.client.close()


# ---------------------------------------------------------------------------------- batches


def _prepare(job: Job, options: dict[str, Any], settings: dict[str, Any]
             ) -> dict[str, Any] | tuple[str, bytes]:
    """The job's result when it needs no worker (up to date, unreadable, unwritable; or, from a
    front-end whose file names other files, converted here with ``settings``), else the sha256
    and bytes of its input."""
    base = {"source": job.src, "output": job.dst}
    frontend = job.reader()
    if not frontend.portable:
        return run_job(job, settings)
    try:
        frontend.check_source(job.src)
        data = Path(job.src).read_bytes()
    except ConvertError as error:
        return {**base, "error": str(error)}
    except OSError as error:
        return {**base, "error": f"{job.src}: cannot read: {error.strerror or error}"}
    sha = hashlib.sha256(data).hexdigest()
    if output_problem(job.dst, sha, options, frontend.version) is None:
        return {**base, "cached": True}
    problem = unwritable(Path(job.dst))
    if problem:
        return {**base, "error": f"{job.src}: cannot write {job.dst}: {problem}"}
    return sha, data


def _accept(who: str, task: _Task, outcome: Any, options: dict[str, Any]) -> dict[str, Any]:
    """The result of a task: its reply checked (a ``.snw`` of the bytes sent, with these
    options, by this converter) and written atomically, or the error that it is not."""
    job = task.job
    base = {"source": job.src, "output": job.dst}
    if isinstance(outcome, _Failed):
        return {**base, "error": outcome.message}
    if not (isinstance(outcome, tuple) and len(outcome) == 2 and isinstance(outcome[0], dict)
            and isinstance(outcome[1], bytes)):
        return {**base, "error": f"{job.src}: the {who} sent {reprlib.repr(outcome)}, "
                                 "expected a (report, bytes) pair; nothing written"}
    report, output = outcome
    theirs, ours = report.pop("converter_version", None), job.reader().version
    if theirs != ours:
        # Its cache key and bytes differ from this client's: refuse, don't mix.
        return {**base, "error": f"{job.src}: the {who} runs another converter "
                                 f"({str(theirs)[:_ERROR_CHARS]}) than this client "
                                 f"({ours}): install the same one on both"}
    if "error" in report:
        line = " ".join(str(report["error"]).split())
        if not line.startswith(f"{job.src}: "):
            line = f"{job.src}: the {who} says: {line}"
        return {**base, "error": line if len(line) <= _ERROR_CHARS else
                f"{line[:_ERROR_CHARS]}... (the {who}'s error, cut)"}
    if not output:
        return {**base, "error": f"{job.src}: the {who} sent no output and no error"}
    with tempfile.TemporaryDirectory(prefix="sinewy-offline-") as scratch:
        reply = Path(scratch) / "reply.snw"
        reply.write_bytes(output)
        problem = output_problem(reply, task.sha, options, ours)
    if problem:
        return {**base, "error": f"{job.src}: the {who} sent {len(output)} bytes that are not "
                                 f"this file's output ({problem.replace(str(reply), 'reply')}); "
                                 "nothing written"}
    try:
        make_folder(Path(job.dst).parent)
        write_atomic(job.dst, output)
    except OSError as error:
        return {**base, "error": f"{job.src}: cannot write {job.dst}: {error.strerror or error}"}
    return {**report, **base, "cached": False}


def _pooled(pool: _LocalPool | _Cluster, planned: list[Job], options: dict[str, Any],
            normalised: dict[str, Any], results: dict[int, dict[str, Any]]) -> Iterator[int]:
    """Run the plan on ``pool``, at most ``pool.capacity()`` tasks in flight; yields the index
    of each job as its result lands in ``results``."""
    waiting = list(enumerate(planned))[::-1]
    busy = 0
    while waiting or busy:
        room = pool.capacity() - busy if waiting else 0
        while waiting and room > 0:
            index, job = waiting.pop()
            prepared = _prepare(job, normalised, options)
            if isinstance(prepared, dict):
                results[index] = prepared
                yield index
                continue
            sha, data = prepared
            pool.submit(_Task(index, job, sha), data, options)
            busy += 1
            room -= 1
        if busy:
            task, outcome = pool.next_done()
            busy -= 1
            results[task.index] = _accept(pool.who, task, outcome, normalised)
            yield task.index


def convert_batch(
    inputs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    jobs: int = 1,
    scheduler: str | None = None,
    timeout: float = TASK_TIMEOUT,
    progress: Progress | None = None,
    frontends: Sequence[Frontend] | None = None,
    **options: Any,
) -> list[dict[str, Any]]:
    """Convert files and folders into ``out``; returns one result per file, in plan order.

    Each file is converted by the front-end its extension names, among ``frontends`` (default:
    every installed one; a lone one converts files of any name); ``options`` are the
    front-ends' ``convert_file`` options, each given only those it takes.
    In this process (``jobs`` 1), in ``jobs`` worker processes, or with ``scheduler`` (a Dask
    distributed address) on that cluster, whose workers get the inputs' bytes and send back the
    outputs' (no shared file system needed); a worker task has ``timeout`` seconds.
    ``progress(iterable, total)`` wraps the stream of finished results (e.g. tqdm). Failures
    are results with an ``"error"`` line. A front-end whose files name other files (not
    ``portable``) converts in this process.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ConvertError(f"-j {jobs}: expected a whole number >= 1 (local worker processes)")
    if isinstance(timeout, bool) or not isinstance(timeout, int | float) or \
            not (math.isfinite(timeout) and timeout > 0):
        raise ConvertError(f"--timeout {timeout}: expected seconds > 0 (per file on a worker)")
    planned = plan_jobs(inputs, out, frontends)
    normalised = check_options(options.get("max_error_mm", 0.1), options.get("influences", 4),
                          options.get("quantise", True), options.get("corner_map", False))
    options = {**options, **normalised}
    wrap = progress or (lambda items, total: items)
    results: dict[int, dict[str, Any]] = {}
    if scheduler is None and (jobs == 1 or len(planned) == 1):
        for i, job in enumerate(wrap(planned, len(planned))):
            results[i] = run_job(job, options)
        return [results[i] for i in range(len(planned))]
    pool = _Cluster(scheduler, timeout) if scheduler is not None else \
        _LocalPool(min(jobs, len(planned)), timeout)
    interrupted = True
    try:
        for _ in wrap(_pooled(pool, planned, options, normalised, results), len(planned)):
            pass
        interrupted = False
    finally:
        pool.close(interrupted)
    return [results[i] for i in range(len(planned))]
