"""Small value types for game code: ``Vec3``, ``Quat``, ``Mat4`` (single values, fast).

They are backed by PyGLM (measured against plain Python in bench/bench_math.py and
docs/math.md), with the engine's conventions at the surface:

- ``Vec3`` *is* ``glm.vec3``: its constructor, indexing and numpy conversion are already x, y, z.
- ``Quat`` wraps ``glm.quat`` because that type is w-first (constructor, indexing, iteration and
  ``numpy.array(q)``); ``Quat(x, y, z, w)``, ``tuple(q)`` and ``numpy.asarray(q)`` are x, y, z, w.
- ``Mat4`` wraps ``glm.mat4`` because that type indexes columns first; ``m[row, col]`` and
  ``numpy.asarray(m)`` follow the engine's row-major storage of column-vector matrices.

The wrapped glm object is ``.glm`` for code that wants PyGLM directly.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
from pyglm import glm
from sinewy.core.math.quat import quat_to_euler

Vec3 = glm.vec3

_AXES = {"X": glm.vec3(1, 0, 0), "Y": glm.vec3(0, 1, 0), "Z": glm.vec3(0, 0, 1)}
_new = object.__new__


class Quat:
    """Rotation quaternion x, y, z, w (immutable). ``a * b`` applies ``b`` first."""

    __slots__ = ("glm",)
    glm: glm.quat

    def __init__(self, x: float = 0.0, y: float = 0.0, z: float = 0.0, w: float = 1.0) -> None:
        self.glm = glm.quat(w, x, y, z)

    @classmethod
    def from_glm(cls, q: glm.quat) -> Quat:
        """Wrap a ``glm.quat`` (no copy)."""
        result = _new(cls)
        result.glm = q
        return result

    @classmethod
    def from_numpy(cls, a: Sequence[float] | np.ndarray) -> Quat:
        """From an x, y, z, w sequence or array of shape (4,)."""
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (4,):
            raise ValueError(f"Quat.from_numpy: expected shape (4,) x, y, z, w, got {a.shape}")
        x, y, z, w = a.tolist()
        return cls(x, y, z, w)

    @classmethod
    def from_axis_angle(cls, axis: Sequence[float], angle: float) -> Quat:
        """Rotation by ``angle`` radians about ``axis`` (normalised here; a zero axis gives the
        identity)."""
        v = glm.vec3(*axis)
        if not glm.dot(v, v) >= 1e-30:
            return cls()
        return cls.from_glm(glm.angleAxis(angle, glm.normalize(v)))

    @classmethod
    def from_euler(cls, angles: Sequence[float], order: str = "XYZ") -> Quat:
        """From X, Y, Z angles in radians applied in ``order`` (see ``quat_from_euler``)."""
        if not isinstance(order, str) or sorted(order.upper()) != ["X", "Y", "Z"]:
            raise ValueError(f"order: expected a permutation of 'XYZ', got {order!r}")
        result = glm.quat()
        for axis in order.upper():
            result = glm.angleAxis(angles["XYZ".index(axis)], _AXES[axis]) * result
        return cls.from_glm(result)

    def to_euler(self, order: str = "XYZ") -> tuple[float, float, float]:
        """X, Y, Z angles in radians for ``order`` (see ``quat_to_euler``; not for hot loops)."""
        x, y, z = quat_to_euler(np.asarray(self), order).tolist()
        return x, y, z

    @property
    def x(self) -> float:
        """x component."""
        return self.glm.x

    @property
    def y(self) -> float:
        """y component."""
        return self.glm.y

    @property
    def z(self) -> float:
        """z component."""
        return self.glm.z

    @property
    def w(self) -> float:
        """w (real) component."""
        return self.glm.w

    def __mul__(self, other: Quat | glm.vec3) -> Quat | glm.vec3:
        """Quaternion product, or a ``Vec3`` rotated by this quaternion."""
        if type(other) is Quat:
            result = _new(Quat)
            result.glm = self.glm * other.glm
            return result
        if isinstance(other, glm.vec3):
            return self.glm * other
        return NotImplemented

    def conj(self) -> Quat:
        """The conjugate (x, y, z negated)."""
        return Quat.from_glm(glm.conjugate(self.glm))

    def inverse(self) -> Quat:
        """The inverse (the conjugate over the squared length)."""
        return Quat.from_glm(glm.inverse(self.glm))

    def normalized(self) -> Quat:
        """This quaternion scaled to unit length."""
        return Quat.from_glm(glm.normalize(self.glm))

    def length(self) -> float:
        """Euclidean length of (x, y, z, w)."""
        return glm.length(self.glm)

    def dot(self, other: Quat) -> float:
        """4D dot product with ``other``."""
        return glm.dot(self.glm, other.glm)

    def slerp(self, other: Quat, t: float) -> Quat:
        """Spherical interpolation towards ``other`` along the shorter arc."""
        return Quat.from_glm(glm.slerp(self.glm, other.glm, t))

    def to_mat4(self) -> Mat4:
        """The rotation matrix (expects a unit quaternion)."""
        return Mat4.from_glm(glm.mat4_cast(self.glm))

    def isclose(self, other: Quat, tol: float = 1e-6) -> bool:
        """Same rotation within ``tol`` (q and -q are the same rotation)."""
        return abs(abs(glm.dot(self.glm, other.glm)) - 1.0) <= tol

    def __iter__(self) -> Iterator[float]:
        q = self.glm
        return iter((q.x, q.y, q.z, q.w))

    def __getitem__(self, index: int) -> float:
        return tuple(self)[index]

    def __len__(self) -> int:
        return 4

    def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
        return np.array(tuple(self), dtype=dtype or np.float32)

    def __eq__(self, other: object) -> bool:
        return type(other) is Quat and self.glm == other.glm

    def __hash__(self) -> int:
        return hash(tuple(self))

    def __repr__(self) -> str:
        q = self.glm
        return f"Quat(x={q.x:.6g}, y={q.y:.6g}, z={q.z:.6g}, w={q.w:.6g})"


class Mat4:
    """4x4 matrix for column vectors (immutable); ``m[row, col]``; ``a @ b`` applies b first."""

    __slots__ = ("glm",)
    glm: glm.mat4

    def __init__(self) -> None:
        """The identity."""
        self.glm = glm.mat4(1.0)

    @classmethod
    def from_glm(cls, m: glm.mat4) -> Mat4:
        """Wrap a ``glm.mat4`` (no copy)."""
        result = _new(cls)
        result.glm = m
        return result

    @classmethod
    def from_numpy(cls, a: np.ndarray) -> Mat4:
        """From a (4, 4) array in the engine's layout (translation in ``a[:3, 3]``)."""
        a = np.asarray(a, dtype=np.float32)
        if a.shape != (4, 4):
            raise ValueError(f"Mat4.from_numpy: expected shape (4, 4), got {a.shape}")
        return cls.from_glm(glm.mat4(np.ascontiguousarray(a)))

    @classmethod
    def from_trs(cls, t: Sequence[float], r: Quat, s: Sequence[float] = (1, 1, 1)) -> Mat4:
        """``T @ R @ S``."""
        m = glm.mat4_cast(r.glm)
        m = glm.scale(m, glm.vec3(*s))
        m[3] = glm.vec4(*t, 1.0)
        return cls.from_glm(m)

    @classmethod
    def look_at(cls, eye: Sequence[float], target: Sequence[float],
                up: Sequence[float] = (0, 1, 0)) -> Mat4:
        """View matrix: camera at ``eye`` looking down -Z towards ``target``. ValueError where
        eye equals target or ``up`` is parallel to the view direction (as ``look_at``)."""
        eye, target, up = glm.vec3(*eye), glm.vec3(*target), glm.vec3(*up)
        forward = target - eye
        if not glm.dot(forward, forward) > 1e-24:
            raise ValueError("Mat4.look_at: eye equals target")
        side = glm.cross(glm.normalize(forward), up)
        if not glm.dot(side, side) > 1e-24:
            raise ValueError("Mat4.look_at: up is parallel to the view direction")
        return cls.from_glm(glm.lookAtRH(eye, target, up))

    @classmethod
    def perspective(cls, fovy: float, aspect: float, near: float, far: float) -> Mat4:
        """OpenGL perspective projection (clip z in [-1, 1]), ``fovy`` in radians; ``far`` may
        be ``inf``. ValueError for the arguments ``perspective`` refuses."""
        for ok, field, expected, value in (
            (0 < fovy < math.pi, "fovy", "0 < fovy < pi radians", fovy),
            (aspect > 0, "aspect", "aspect > 0", aspect),
            (near > 0, "near", "near > 0", near),
            (far > near, "far", "far > near", far),
        ):
            if not ok:
                raise ValueError(f"Mat4.perspective: {field}: expected {expected}, got {value}")
        if math.isinf(far):
            return cls.from_glm(glm.infinitePerspectiveRH(fovy, aspect, near))
        return cls.from_glm(glm.perspectiveRH_NO(fovy, aspect, near, far))

    @classmethod
    def orthographic(cls, left: float, right: float, bottom: float, top: float,
                     near: float, far: float) -> Mat4:
        """OpenGL orthographic projection (clip z in [-1, 1]); ValueError for an empty box."""
        for a, b, field in ((left, right, "right"), (bottom, top, "top"), (near, far, "far")):
            if a == b:
                raise ValueError(f"Mat4.orthographic: {field}: expected {field} != {a}, got {b}")
        return cls.from_glm(glm.orthoRH_NO(left, right, bottom, top, near, far))

    def __matmul__(self, other: Mat4) -> Mat4:
        if type(other) is not Mat4:
            return NotImplemented
        result = _new(Mat4)
        result.glm = self.glm * other.glm
        return result

    def transform_point(self, p: glm.vec3) -> glm.vec3:
        """``M @ (p, 1)`` without the divide by w."""
        return glm.vec3(self.glm * glm.vec4(p, 1.0))

    def transform_vector(self, v: glm.vec3) -> glm.vec3:
        """``M @ (v, 0)``: the direction ``v`` under the linear part."""
        return glm.vec3(self.glm * glm.vec4(v, 0.0))

    def inverse(self) -> Mat4:
        """The general inverse."""
        return Mat4.from_glm(glm.inverse(self.glm))

    def affine_inverse(self) -> Mat4:
        """Inverse of an affine matrix (last row 0 0 0 1), cheaper than ``inverse``."""
        return Mat4.from_glm(glm.affineInverse(self.glm))

    def transposed(self) -> Mat4:
        """The transpose."""
        return Mat4.from_glm(glm.transpose(self.glm))

    @property
    def translation(self) -> glm.vec3:
        """The translation column ``m[:3, 3]``."""
        return glm.vec3(self.glm[3])

    def __getitem__(self, index: tuple[int, int]) -> float:
        row, col = index
        return self.glm[col][row]

    def __array__(self, dtype: object = None, copy: object = None) -> np.ndarray:
        return np.array(self.glm, dtype=dtype or np.float32)

    def __eq__(self, other: object) -> bool:
        return type(other) is Mat4 and self.glm == other.glm

    def __hash__(self) -> int:
        return hash(self.glm.to_tuple())

    def __repr__(self) -> str:
        rows = np.asarray(self).tolist()
        return "Mat4(" + ", ".join(str([round(v, 6) for v in r]) for r in rows) + ")"
