"""Benchmarks of sinewy.core.math: batch slerp and quat->matrix against PyGLM loops, and one
quaternion multiply on the value types against the plain-Python alternative.

Run: ``.venv/bin/python bench/bench_math.py``. Values are nanoseconds per element.
"""

from __future__ import annotations

import os

import numpy as np
from _common import best_time, record
from pyglm import glm
from sinewy.core import math as sm
from sinewy.core.math import Quat

GLM_SUBSET = 100_000  # the PyGLM loops for 1M elements run on this many and scale linearly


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


def params(n: int, glm_n: int, **extra: object) -> dict[str, object]:
    return {"n": n, "chunk": sm._kernels.CHUNK, "dtype": "float32", "cpus": os.cpu_count(),
            "baseline_elements_timed": glm_n,
            "baseline_scaled": glm_n != n, **extra}


def bench_batch(label: str, n: int, rng: np.random.Generator) -> None:
    q0, q1 = random_quats(rng, n), random_quats(rng, n)
    out = np.empty((n, 4), np.float32)
    mats = np.empty((n, 4, 4), np.float32)
    glm_n = min(n, GLM_SUBSET)
    g0, g1 = as_glm(q0[:glm_n]), as_glm(q1[:glm_n])
    repeat = 7 if n <= 10_000 else 5

    ours = best_time(lambda: sm.slerp(q0, q1, 0.3, out=out), repeat=repeat) / n
    theirs = best_time(lambda: [glm.slerp(a, b, 0.3) for a, b in zip(g0, g1, strict=True)],
                       repeat=3) / glm_n
    record(f"math.slerp.{label}", ours * 1e9, "ns", "PyGLM loop glm.slerp", theirs * 1e9,
           params(n, glm_n, t="scalar 0.3", out="preallocated"))

    ours = best_time(lambda: sm.quat_to_mat4(q0, out=mats), repeat=repeat) / n
    theirs = best_time(lambda: [glm.mat4_cast(a) for a in g0], repeat=3) / glm_n
    record(f"math.quat_to_mat.{label}", ours * 1e9, "ns", "PyGLM loop glm.mat4_cast",
           theirs * 1e9, params(n, glm_n, function="quat_to_mat4", out="preallocated"))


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
    numpy_slerp = best_time(lambda: sm.slerp(one[0], one[1], 0.3), number=2000)
    record("math.scalar.quat_mul", ours * 1e9, "ns", "plain-Python __slots__ quaternion",
           plain * 1e9, {"chosen": "Quat wrapping glm.quat", "raw_glm_quat_ns": raw * 1e9,
                         "loop_overhead_ns_included": empty * 1e9,
                         "batch_quat_mul_one_element_ns": numpy_single * 1e9,
                         "batch_slerp_one_element_ns": numpy_slerp * 1e9})


if __name__ == "__main__":
    generator = np.random.default_rng(1)
    bench_batch("10k", 10_000, generator)
    bench_batch("1m", 1_000_000, generator)
    bench_scalar()
