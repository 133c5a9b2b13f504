"""Axis and unit conversion: conjugating a TRS equals conjugating its matrix."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from sinewy.fbx import space


def trs_matrix(t: np.ndarray, q: np.ndarray, s: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m


AXES = [axes for axes in itertools.permutations(range(6), 3)
        if len({a // 2 for a in axes}) == 3]


@pytest.mark.parametrize("axes", [*AXES[::5], (0, 4, 3), (0, 2, 4)])
def test_convert_trs_matches_conjugated_matrix(axes: tuple[int, int, int]) -> None:
    rng = np.random.default_rng(sum(axes))
    permutation = space.axis_permutation(*axes)
    conversion = space.source_to_engine(permutation, 0.01)
    t = rng.normal(size=3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    s = rng.uniform(0.5, 2.0, size=3)
    t2, q2, s2 = space.convert_trs(permutation, 0.01, t, q, s)
    expected = space.convert_matrices(conversion, trs_matrix(t, q, s))
    np.testing.assert_allclose(trs_matrix(t2, q2, s2), expected, atol=1e-12)
    p = rng.normal(size=3)
    np.testing.assert_allclose(space.convert_points(conversion, p),
                               (conversion @ np.r_[p, 1])[:3])


def test_z_up_source() -> None:
    """Blender/3ds Max style +Z up, -Y front: source up (z) becomes engine +Y."""
    permutation = space.axis_permutation(0, 4, 3)
    np.testing.assert_array_equal(permutation @ [0, 0, 1], [0, 1, 0])
    np.testing.assert_array_equal(permutation @ [0, -1, 0], [0, 0, 1])
    assert space.axis_names(permutation) == ["+X", "+Z", "-Y"]


def test_invalid_axes() -> None:
    with pytest.raises(ValueError, match="distinct"):
        space.axis_permutation(0, 1, 4)
    with pytest.raises(ValueError):
        space.axis_permutation(6, 6, 6)
