"""Benchmarks of sinewy.core.math: batch slerp and quat->matrix against PyGLM loops (what a
PyGLM user writes) and against whole-array numpy expressions (the realistic best alternative),
and one quaternion multiply on the value types against plain Python and raw glm.quat. Every
baseline runs on all n elements, 1M included.

Run: ``.venv/bin/python bench/bench_math.py``. Values are nanoseconds per element.
"""

from __future__ import annotations

import os

import numpy as np
from _common import best_time, record
from pyglm import glm
from sinewy.core import math as sm
from sinewy.core.math import Quat


class PlainQuat:
    """The plain-Python value type measured against the PyGLM-backed ``Quat``."""

    __slots__ = ("w", "x", "y", "z")

    def __init__(self, x: float = 0.0, y: float = 0.0, z: float = 0.0, w: float = 1.0) -> None:
        self.x, self.y, self.z, self.w = x, y, z, w

    def __mul__(self, o: PlainQuat) -> PlainQuat:
        ax, ay, az, aw = self.x, self.y, self.z, self.w
        bx, by, bz, bw = o.x, o.y, o.z, o.w
        return PlainQuat(
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        )


def random_quats(rng: np.random.Generator, n: int) -> np.ndarray:
    q = rng.normal(size=(n, 4)).astype(np.float32)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def as_glm(q: np.ndarray) -> list[glm.quat]:
    return [glm.quat(w, x, y, z) for x, y, z, w in q.tolist()]


def numpy_slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    """Slerp as a numpy user writes it: whole-array expressions, shorter arc, lerp when close."""
    dot = np.einsum("ij,ij->i", q0, q1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.minimum(np.abs(dot), 1.0)
    theta = np.arccos(dot)
    sin = np.sin(theta)
    near = sin < 1e-3
    safe = np.where(near, 1.0, sin)
    w0 = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    w1 = np.where(near, t, np.sin(t * theta) / safe)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def numpy_quat_to_mat4(q: np.ndarray) -> np.ndarray:
    """Rotation matrices from xyzw quaternions as whole-array numpy expressions."""
    x, y, z, w = q.T
    m = np.zeros((len(q), 4, 4), q.dtype)
    m[:, 0, 0] = 1 - 2 * (y * y + z * z)
    m[:, 0, 1] = 2 * (x * y - z * w)
    m[:, 0, 2] = 2 * (x * z + y * w)
    m[:, 1, 0] = 2 * (x * y + z * w)
    m[:, 1, 1] = 1 - 2 * (x * x + z * z)
    m[:, 1, 2] = 2 * (y * z - x * w)
    m[:, 2, 0] = 2 * (x * z - y * w)
    m[:, 2, 1] = 2 * (y * z + x * w)
    m[:, 2, 2] = 1 - 2 * (x * x + y * y)
    m[:, 3, 3] = 1
    return m


def params(n: int, **extra: object) -> dict[str, object]:
    return {"n": n, "chunk": sm._kernels.CHUNK, "dtype": "float32", "cpus": os.cpu_count(),
            "baseline_elements_timed": n, **extra}


def bench_batch(label: str, n: int, rng: np.random.Generator) -> None:
    q0, q1 = random_quats(rng, n), random_quats(rng, n)
    out = np.empty((n, 4), np.float32)
    mats = np.empty((n, 4, 4), np.float32)
    g0, g1 = as_glm(q0), as_glm(q1)
    repeat = 7 if n <= 10_000 else 5
    np.testing.assert_allclose(numpy_slerp(q0, q1, 0.3), sm.slerp(q0, q1, 0.3), atol=1e-5)
    np.testing.assert_allclose(numpy_quat_to_mat4(q0), sm.quat_to_mat4(q0), atol=1e-5)

    ours = best_time(lambda: sm.slerp(q0, q1, 0.3, out=out), repeat=repeat) / n
    theirs = best_time(lambda: [glm.slerp(a, b, 0.3) for a, b in zip(g0, g1, strict=True)],
                       repeat=3) / n
    plain = best_time(lambda: numpy_slerp(q0, q1, 0.3), repeat=repeat) / n
    measure = params(n, t="scalar 0.3", out="preallocated")
    record(f"math.slerp.{label}", ours * 1e9, "ns", "PyGLM loop glm.slerp", theirs * 1e9,
           measure)
    record(f"math.slerp.{label}.numpy", ours * 1e9, "ns", "vectorised numpy slerp",
           plain * 1e9, measure)

    ours = best_time(lambda: sm.quat_to_mat4(q0, out=mats), repeat=repeat) / n
    theirs = best_time(lambda: [glm.mat4_cast(a) for a in g0], repeat=3) / n
    plain = best_time(lambda: numpy_quat_to_mat4(q0), repeat=repeat) / n
    measure = params(n, function="quat_to_mat4", out="preallocated")
    record(f"math.quat_to_mat.{label}", ours * 1e9, "ns", "PyGLM loop glm.mat4_cast",
           theirs * 1e9, measure)
    record(f"math.quat_to_mat.{label}.numpy", ours * 1e9, "ns", "vectorised numpy expressions",
           plain * 1e9, measure)


def bench_scalar() -> None:
    number = 200_000
    a, b = Quat(0.1, 0.2, 0.3, 0.9), Quat(0.3, 0.2, 0.1, 0.8)
    pa, pb = PlainQuat(0.1, 0.2, 0.3, 0.9), PlainQuat(0.3, 0.2, 0.1, 0.8)
    ga, gb = a.glm, b.glm

    def loop(x: object, y: object) -> None:
        for _ in range(number):
            x * y

    ours = best_time(lambda: loop(a, b)) / number
    plain = best_time(lambda: loop(pa, pb)) / number
    raw = best_time(lambda: loop(ga, gb)) / number
    empty = best_time(lambda: [None for _ in range(number)]) / number
    one = np.array([list(a)], np.float32), np.array([list(b)], np.float32)
    numpy_single = best_time(lambda: sm.quat_mul(*one), number=2000)
    numpy_one_slerp = best_time(lambda: sm.slerp(one[0], one[1], 0.3), number=2000)
    measure = {"chosen": "Quat wrapping glm.quat", "loop_overhead_ns_included": empty * 1e9,
               "batch_quat_mul_one_element_ns": numpy_single * 1e9,
               "batch_slerp_one_element_ns": numpy_one_slerp * 1e9}
    record("math.scalar.quat_mul", ours * 1e9, "ns", "plain-Python __slots__ quaternion",
           plain * 1e9, measure)
    record("math.scalar.quat_mul.glm", ours * 1e9, "ns", "raw glm.quat (no wrapper)",
           raw * 1e9, measure)


if __name__ == "__main__":
    generator = np.random.default_rng(1)
    bench_batch("10k", 10_000, generator)
    bench_batch("1m", 1_000_000, generator)
    bench_scalar()
