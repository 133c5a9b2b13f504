"""Shared benchmark plumbing: timing with the baseline in the same process, and the results file.

Every benchmark appends one JSON object per measure to ``build/bench/results.jsonl``::

    {"name", "value", "unit", "baseline", "baseline_value", "ratio", "params"}

with ``ratio`` > 1 meaning sinewy is faster: ``baseline_value / value`` for times and sizes
(lower is better), ``value / baseline_value`` for rates (units ending in ``/s``, and ``fps``:
higher is better), so that every row reads the same way.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "build" / "bench" / "results.jsonl"
SHARED = ROOT.parent / "shared"
sys.path.insert(0, str(ROOT / "tests"))  # clip_error, clip_playback: the tests' measures


def best_time(fn: Callable[[], object], *, repeat: int = 7, number: int = 1,
              clock: Callable[[], float] = time.perf_counter) -> float:
    """Best time in seconds of ``number`` calls of ``fn``, over ``repeat`` rounds, per call:
    wall time, or ``clock=time.process_time`` for this process's CPU time."""
    best = float("inf")
    for _ in range(repeat):
        start = clock()
        for _ in range(number):
            fn()
        best = min(best, (clock() - start) / number)
    return best


def is_rate(unit: str) -> bool:
    """Whether a unit is higher-is-better (``vertices/s``, ``fps``)."""
    return unit.endswith("/s") or unit == "fps"


def _ratio(value: float, baseline_value: float, unit: str) -> float:
    better, worse = (value, baseline_value) if is_rate(unit) else (baseline_value, value)
    return better / worse if worse else float("inf")


def record(
    name: str,
    value: float,
    unit: str,
    baseline: str,
    baseline_value: float,
    params: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Append one measure to the results file and print it; returns the row."""
    row = {
        "name": name,
        "value": value,
        "unit": unit,
        "baseline": baseline,
        "baseline_value": baseline_value,
        "ratio": _ratio(value, baseline_value, unit),
        "params": params or {},
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with RESULTS.open("a") as out:
        out.write(json.dumps(row) + "\n")
    print(f"{name:32s} {value:12.4g} {unit:8s} baseline {baseline}: {baseline_value:.4g}"
          f"  ratio {row['ratio']:.2f}")
    return row
