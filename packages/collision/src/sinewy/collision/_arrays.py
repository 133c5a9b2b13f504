"""Array helpers of the collision package: kept scratch arrays, range expansion, row gathers."""

from __future__ import annotations

import numpy as np


class Scratch:
    """Named arrays that grow (by doubling) and are kept, so that a frame allocates nothing."""

    def __init__(self) -> None:
        self._arrays: dict[str, np.ndarray] = {}

    def get(self, name: str, size: int, dtype: type, *row: int) -> np.ndarray:
        """``size`` rows (of shape ``row``) of the array called ``name``."""
        array = self._arrays.get(name)
        if array is None or len(array) < size:
            rows = max(size, 2 * len(array) if array is not None else 64)
            array = np.empty((rows, *row), dtype)
            self._arrays[name] = array
        return array[:size]

    def arange(self, size: int) -> np.ndarray:
        array = self._arrays.get("arange")
        if array is None or len(array) < size:
            array = np.arange(max(size, 64 if array is None else 2 * len(array)), dtype=np.int64)
            self._arrays["arange"] = array
        return array[:size]


def expand_ranges(
    first: np.ndarray, start: np.ndarray, count: np.ndarray, scratch: Scratch | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The pairs ``(first[k], start[k] + t)`` for ``t < count[k]``, k by k (``count >= 0``).

    What ``np.repeat`` does, into kept scratch arrays: each range's value minus the previous
    range's is placed where the range begins, and the running sum repeats it over the range."""
    s = scratch or Scratch()
    nonempty = np.greater(count, 0, out=s.get("nonempty", len(count), np.bool_))
    ranges = int(np.count_nonzero(nonempty))
    sizes = np.compress(nonempty, count, out=s.get("sizes", ranges, np.int64))
    total = int(sizes.sum())
    if not total:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    begin = np.cumsum(sizes, out=s.get("begin", ranges, np.int64))
    begin -= sizes
    a = s.get("pair_a", total, np.int64)
    b = s.get("pair_b", total, np.int64)
    values = s.get("values", ranges, np.int64)
    steps = s.get("steps", ranges, np.int64)
    for source, out in ((first, a), (start, b)):
        np.compress(nonempty, source, out=values)
        if out is b:
            values -= begin
        steps[0] = values[0]
        np.subtract(values[1:], values[:-1], out=steps[1:])
        out.fill(0)
        out[begin] = steps
        np.cumsum(out, out=out)
    b += s.arange(total)
    return a, b


def take(values: np.ndarray, index: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``values[index]`` along the first axis (rows), into ``out`` if given. numpy's fancy
    indexing of rows (``(N, 3)``, ``(N, 4, 4)``) is many times slower than ``take``; the
    indices are valid, and ``take``'s default mode would copy through a buffer."""
    return np.take(values, index, axis=0, out=out, mode="clip")
