"""BLAS threads for sinewy's small matrix products.

sinewy's batch math (``sinewy.core.math``) runs many small products: batched 4x4 matrices and
``(n, 4) @ (4, p)`` rows against constant matrices. numpy's bundled OpenBLAS starts one thread
per core for each, which on a busy or small machine costs several times the CPU of one thread
(and gives the same numbers). The runtime (``App``) and the converter pin BLAS to
``SINEWY_BLAS_THREADS`` threads (default 1) through threadpoolctl, once per process;
``SINEWY_BLAS_THREADS=keep`` leaves numpy's own setting. Code that uses the math alone calls
``pin_blas_threads()`` itself.
"""

from __future__ import annotations

import os
import warnings

ENV = "SINEWY_BLAS_THREADS"
DEFAULT_THREADS = 1
_pinned: int | None = None  # the thread count this process was pinned to (0: left alone)


def configured_threads(environ: dict[str, str] | os._Environ[str] = os.environ) -> int | None:
    """The BLAS thread count ``SINEWY_BLAS_THREADS`` asks for: a whole number >= 1, or None for
    ``keep`` (leave BLAS as it is); unset, 1. A bad value warns (one line) and gives 1."""
    raw = environ.get(ENV, "").strip()
    if not raw:
        return DEFAULT_THREADS
    if raw.lower() == "keep":
        return None
    if raw.isdigit() and int(raw) >= 1:
        return int(raw)
    warnings.warn(f"{ENV}={raw!r}: expected a whole number >= 1 or 'keep'; using "
                  f"{DEFAULT_THREADS} thread", RuntimeWarning, stacklevel=2)
    return DEFAULT_THREADS


def pin_blas_threads(threads: int | None = None) -> int | None:
    """Limit the process's BLAS libraries to ``threads`` threads (default: as configured by
    ``SINEWY_BLAS_THREADS``); returns the count set, or None when left alone. Pinning again to
    the same count does nothing (the first call costs a few milliseconds)."""
    global _pinned
    if threads is None:
        threads = configured_threads()
        if threads is None:
            return None
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"pin_blas_threads: expected a whole number >= 1, got {threads!r}")
    if _pinned != threads:
        import numpy  # noqa: F401  (loads its BLAS: threadpoolctl sets only loaded libraries)
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=threads, user_api="blas")
        _pinned = threads
    return threads
