"""Batch math on float32 numpy arrays and small value types for single values.

Batch functions take arrays with any leading batch shape: vectors (..., 3), quaternions
(..., 4) stored x, y, z, w, matrices (..., 4, 4) for column vectors; batch shapes broadcast and
most take ``out=`` to write into a preallocated array of the result's type. float64 operands
give float64 results (for offline precision); anything else computes in float32. See
docs/math.md.
"""

from sinewy.core.math.matrix import (
    WorldPass,
    affine_inverse,
    look_at,
    mat_to_quat,
    orthographic,
    perspective,
    quat_to_mat3,
    quat_to_mat4,
    transform_points,
    transform_vectors,
    trs_compose,
    trs_decompose,
    world_matrices,
)
from sinewy.core.math.quat import (
    ORDERS,
    nlerp,
    quat_conj,
    quat_from_axis_angle,
    quat_from_euler,
    quat_inverse,
    quat_mul,
    quat_normalize,
    quat_rotate,
    quat_to_axis_angle,
    quat_to_euler,
    slerp,
)
from sinewy.core.math.values import Mat4, Quat, Vec3
from sinewy.core.math.vector import cross, dot, length, lerp, normalize

__all__ = [
    "ORDERS",
    "Mat4",
    "Quat",
    "Vec3",
    "WorldPass",
    "affine_inverse",
    "cross",
    "dot",
    "length",
    "lerp",
    "look_at",
    "mat_to_quat",
    "nlerp",
    "normalize",
    "orthographic",
    "perspective",
    "quat_conj",
    "quat_from_axis_angle",
    "quat_from_euler",
    "quat_inverse",
    "quat_mul",
    "quat_normalize",
    "quat_rotate",
    "quat_to_axis_angle",
    "quat_to_euler",
    "quat_to_mat3",
    "quat_to_mat4",
    "slerp",
    "transform_points",
    "transform_vectors",
    "trs_compose",
    "trs_decompose",
    "world_matrices",
]
