"""Axis and unit conversion from an FBX file's space to the engine's (metres, Y up, right-handed).

The conversion is one matrix ``C = unit_metres * P`` where ``P`` is the signed permutation whose
rows are the source's right, up and front axes: engine x = source right, y = up, z = front
(towards the viewer; cameras look down -Z). Every transform ``M`` of the source becomes
``C @ M @ C^-1`` and every point ``p`` becomes ``C @ p``, so each world matrix, local TRS, inverse
bind and geometric transform keeps its meaning and ``skinned' = C @ skinned``. ``P`` is
orthonormal, so conjugating a local TRS keeps it a TRS: ``t' = unit * P t``, ``q'`` rotates
about ``det(P) * P axis``, ``s'`` permutes the scale components.
"""

from __future__ import annotations

import numpy as np

#: ufbx CoordinateAxis values 0..5: +X -X +Y -Y +Z -Z as unit vectors.
_AXIS_VECTORS = np.array(
    [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64
)


def axis_permutation(right: int, up: int, front: int) -> np.ndarray:
    """The signed permutation ``P`` (3, 3) float64 mapping source coordinates to engine ones.

    Raises ``ValueError`` when the three axes are not distinct axes 0..5."""
    axes = (right, up, front)
    if any(not 0 <= a <= 5 for a in axes) or len({a // 2 for a in axes}) != 3:
        raise ValueError(f"coordinate axes {axes} are not three distinct axes")
    return _AXIS_VECTORS[list(axes)].copy()


def axis_names(permutation: np.ndarray) -> list[str]:
    """The source's right, up and front axes as names ("+X", "-Z", ...)."""
    return [f"{'-' if row.sum() < 0 else '+'}{'XYZ'[int(np.argmax(np.abs(row)))]}"
            for row in permutation]


def source_to_engine(permutation: np.ndarray, unit_metres: float) -> np.ndarray:
    """``C`` (4, 4) float64 for column vectors: source position -> engine position."""
    matrix = np.eye(4)
    matrix[:3, :3] = unit_metres * permutation
    return matrix


def convert_points(conversion: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Positions ``(..., 3)`` in source space -> engine space (float64)."""
    return points @ conversion[:3, :3].T + conversion[:3, 3]


def convert_directions(permutation: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Directions (normals) ``(..., 3)`` -> engine axes (no unit scale)."""
    return directions @ permutation.T


def convert_matrices(conversion: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    """Transforms ``(..., 4, 4)`` -> ``C @ M @ C^-1``."""
    return conversion @ matrices @ np.linalg.inv(conversion)


def convert_trs(
    permutation: np.ndarray,
    unit_metres: float,
    translation: np.ndarray,
    rotation: np.ndarray,
    scale: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local TRS ``(..., 3)``, ``(..., 4)`` xyzw, ``(..., 3)`` -> the conjugated TRS (float64)."""
    handed = np.linalg.det(permutation)
    t = unit_metres * (translation @ permutation.T)
    q = np.empty(np.shape(rotation), dtype=np.float64)
    q[..., :3] = handed * (rotation[..., :3] @ permutation.T)
    q[..., 3] = rotation[..., 3]
    s = scale @ np.abs(permutation).T
    return t, q, s
