"""Shared benchmark plumbing: timing with the baseline in the same process, and the results file.

Rows are in CPU time: ``best_time`` measures this process's CPU time (every thread counted,
and the children it waited for), the best of its rounds, with the median and the wall time of
the same rounds carried along (``Timing``) into the row's params (``wall``, ``median``, ...).
On a shared machine wall time measures the other tenants; CPU time and same-run ratios are
what hold still.

Every benchmark appends one JSON object per measure to ``build/bench/results.jsonl``::

    {"name", "value", "unit", "baseline", "baseline_value", "ratio", "params"}

with ``ratio`` > 1 meaning sinewy is faster: ``baseline_value / value`` for times and sizes
(lower is better), ``value / baseline_value`` for rates (units ending in ``/s``, and ``fps``:
higher is better), so that every row reads the same way.
"""

from __future__ import annotations

import json
import resource
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sinewy.core.blas import pin_blas_threads

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "build" / "bench" / "results.jsonl"
SHARED = ROOT.parent / "shared"
sys.path.insert(0, str(ROOT / "tests"))  # clip_error, clip_playback: the tests' measures
# BLAS as the runtime and the converter run it (one thread: sinewy.core.blas); bench_blas.py
# measures the difference.
pin_blas_threads()


class Timing(float):
    """A measure in CPU time (``cpu_clock``: every thread, llvmpipe's and BLAS's too), the best
    of its rounds, carrying the median round and the wall time of the same rounds (``median``,
    ``wall``, ``wall_median``). Scaling it (``t / n * 1e9``) or taking a rate (``count / t``)
    keeps them, so ``record`` puts them in the row's params."""

    median: float
    wall: float
    wall_median: float

    def __new__(cls, cpu: float, median: float, wall: float, wall_median: float) -> Timing:
        made = super().__new__(cls, cpu)
        made.median, made.wall, made.wall_median = median, wall, wall_median
        return made

    def _map(self, f: Callable[[float], float]) -> Timing:
        return Timing(f(float(self)), f(self.median), f(self.wall), f(self.wall_median))

    def __mul__(self, k: object) -> Timing | float:
        if isinstance(k, Timing) or not isinstance(k, int | float):
            return float(self) * k
        return self._map(lambda x: x * k)

    __rmul__ = __mul__

    def __truediv__(self, k: object) -> Timing | float:
        if isinstance(k, Timing) or not isinstance(k, int | float):
            return float(self) / k
        return self._map(lambda x: x / k)

    def __rtruediv__(self, k: object) -> Timing | float:
        """``count / t``: a rate per CPU-second (its best is the fastest round)."""
        if not isinstance(k, int | float):
            return k / float(self)
        return self._map(lambda x: k / x if x else float("inf"))


def cpu_clock() -> float:
    """CPU seconds of this process (every thread) and of its children that have ended (a
    reader child, a ``sinewy`` command run by a benchmark)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def best_time(fn: Callable[[], object], *, repeat: int = 7, number: int = 1,
              setup: Callable[[], object] | None = None) -> Timing:
    """Seconds per call of ``number`` calls of ``fn``, over ``repeat`` rounds: the least CPU time
    of a round, with its median and the rounds' wall time (``Timing``). ``setup`` runs before
    each round, untimed."""
    cpu, wall = [], []
    for _ in range(repeat):
        if setup is not None:
            setup()
        start, start_wall = cpu_clock(), time.perf_counter()
        for _ in range(number):
            fn()
        cpu.append((cpu_clock() - start) / number)
        wall.append((time.perf_counter() - start_wall) / number)
    return Timing(min(cpu), statistics.median(cpu), min(wall), statistics.median(wall))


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
    """Append one measure to the results file and print it; returns the row. A ``Timing``
    value or baseline adds its wall time and median to the params (``wall``, ``median``,
    ``baseline_wall``, ``baseline_median``, and ``ratio_median`` when both are)."""
    params = dict(params or {})
    for prefix, measure in (("", value), ("baseline_", baseline_value)):
        if isinstance(measure, Timing):
            params[prefix + "wall"] = measure.wall
            params[prefix + "wall_median"] = measure.wall_median
            params[prefix + "median"] = measure.median
    if isinstance(value, Timing) and isinstance(baseline_value, Timing):
        params["ratio_median"] = _ratio(value.median, baseline_value.median, unit)
        params["ratio_wall"] = _ratio(value.wall, baseline_value.wall, unit)
    params.setdefault("clock", "process CPU time, best of rounds" if isinstance(value, Timing)
                      else "see params")
    row = {
        "name": name,
        "value": float(value),
        "unit": unit,
        "baseline": baseline,
        "baseline_value": float(baseline_value),
        "ratio": _ratio(float(value), float(baseline_value), unit),
        "params": params,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with RESULTS.open("a") as out:
        out.write(json.dumps(row) + "\n")
    wall = f"  (wall {params['wall']:.4g})" if "wall" in params else ""
    print(f"{name:32s} {value:12.4g} {unit:8s}{wall} baseline {baseline}: {baseline_value:.4g}"
          f"  ratio {row['ratio']:.2f}")
    return row
