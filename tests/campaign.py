"""Fuzz campaigns: a bounded part runs in every test run, the whole under ``SINEWY_LONG=1``.

Seeds rotate (one per day, so that CI explores new cases over time and a failure is repeatable
that day); ``SINEWY_SEED=N`` repeats a run. Hypothesis-driven campaigns draw their own seed per
run and print a reproduction on failure.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
from collections.abc import Callable
from datetime import date
from pathlib import Path

import pytest

LONG = os.environ.get("SINEWY_LONG") == "1"
SEED = int(os.environ.get("SINEWY_SEED") or date.today().toordinal())


def cases(long: int, bounded: int) -> int:
    """How many cases a campaign runs: ``long`` under SINEWY_LONG=1, else ``bounded``."""
    return long if LONG else bounded


def seed(offset: int = 0) -> int:
    """This run's seed for one campaign (``offset`` tells campaigns apart)."""
    return SEED + offset


def cap_address_space(extra: int) -> None:
    """In a campaign's child: cap the address space at its size now + ``extra`` bytes (Linux;
    a lower cap in force is kept), so a regression fails instead of swapping."""
    if sys.platform != "linux":
        return
    with open("/proc/self/status") as status:
        vm = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmSize"))
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY or soft > vm + extra:
        resource.setrlimit(resource.RLIMIT_AS, (vm + extra, hard))


def serve(config: dict, *, address_space: int, warm: Callable[[Path], object],
          run: Callable[[Path, dict], dict]) -> None:
    """A campaign child's main: ``warm(folder)`` (the imports and bases: the memory to start
    from), then ``run(folder, config)`` under the address-space cap; prints ``RESULT`` with
    the peak RSS growth over the run."""
    cap_address_space(address_space)
    with tempfile.TemporaryDirectory(prefix="sinewy_fuzz_") as folder:
        warm(Path(folder))
        start = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
        result = run(Path(folder), config)
        result["rss_growth"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - start
    print("RESULT " + json.dumps(result), flush=True)


def run_child(script: str, config: dict, timeout: float, rss_growth: int) -> dict:
    """Run ``python script CONFIG`` (a campaign printing each case, then ``RESULT {json}``)
    and return the result; a crash, a hang or no result fails the test naming the last case,
    and so does any failed case or a peak RSS growth over ``rss_growth`` bytes."""
    try:
        done = subprocess.run([sys.executable, script, json.dumps(config)], capture_output=True,
                              text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as expired:
        out = expired.stdout or ""
        lines = (out.decode() if isinstance(out, bytes) else out).splitlines()
        pytest.fail(f"the fuzz child hung at case {lines[-1] if lines else '(none)'}")
    lines = done.stdout.splitlines()
    if done.returncode or not lines or not lines[-1].startswith("RESULT "):
        last = lines[-1] if lines else "(no case started)"
        pytest.fail(f"the fuzz child ended with status {done.returncode} at case {last}: "
                    f"{done.stderr[-3000:]}")
    result = json.loads(lines[-1].removeprefix("RESULT "))
    assert result["failed"] == 0, "\n".join(result["failures"])
    assert result["rss_growth"] <= rss_growth, result["rss_growth"]
    return result
