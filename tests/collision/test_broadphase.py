"""The broadphase finds exactly the pairs that brute force finds."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from sinewy.collision._arrays import expand_ranges
from sinewy.collision.broadphase import Broadphase


def brute_pairs(centres: np.ndarray, radii: np.ndarray) -> set[tuple[int, int]]:
    """Every pair with squared distance <= squared sum of radii, in float64, by broadcasting."""
    c = centres.astype(np.float64)
    r = radii.astype(np.float64)
    d2 = ((c[:, None, :] - c[None, :, :]) ** 2).sum(-1)
    i, j = np.nonzero(np.triu(d2 <= (r[:, None] + r[None, :]) ** 2, 1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def found_pairs(broadphase: Broadphase, centres: np.ndarray, radii: np.ndarray):
    i, j = broadphase.pairs(centres, radii)
    assert (i < j).all()
    found = list(zip(i.tolist(), j.tolist(), strict=True))
    assert len(found) == len(set(found)), "a pair reported twice"
    return set(found)


@st.composite
def scenes(draw):
    n = draw(st.integers(0, 80))
    spread = draw(st.sampled_from([0.0, 1.0, 10.0, 1000.0]))
    centres = draw(hnp.arrays(np.float32, (n, 3), elements=st.floats(-1, 1, width=32)))
    radii = draw(hnp.arrays(np.float32, n, elements=st.floats(0, 1, width=32)))
    big = draw(st.floats(1, 50, width=32))  # a few spheres far larger than the rest
    radii[: draw(st.integers(0, 3))] *= big
    snap = draw(st.booleans())  # on a lattice: exact touching, shared cells and bins
    if snap:
        centres = np.round(centres * 4) / 4
        radii = np.round(radii * 8) / 8
    density = draw(st.sampled_from([1 / 32, 1 / 8, 1 / 3]))  # sparse to crowded
    return centres * np.float32(spread), radii * np.float32(max(spread, 1) * density)


@settings(max_examples=300, deadline=None)
@given(scenes())
def test_finds_exactly_the_brute_force_pairs(scene) -> None:
    centres, radii = scene
    assert found_pairs(Broadphase(), centres, radii) == brute_pairs(centres, radii)


def test_moving_spheres_frame_after_frame_with_one_broadphase() -> None:
    """Kept scratch arrays never leak one frame's pairs into the next."""
    rng = np.random.default_rng(2)
    broadphase = Broadphase()
    centres = rng.uniform(0, 20, (800, 3)).astype(np.float32)
    radii = rng.uniform(0.1, 0.9, 800).astype(np.float32)
    velocity = rng.normal(size=(800, 3)).astype(np.float32)
    sizes = []
    for frame in range(12):
        n = 800 - 50 * (frame % 4)  # the count changes too
        assert found_pairs(broadphase, centres[:n], radii[:n]) == brute_pairs(centres[:n],
                                                                              radii[:n])
        sizes.append(broadphase.tests)
        centres += velocity * 0.3
    assert min(sizes) > 0


def test_prunes_most_pairs() -> None:
    rng = np.random.default_rng(3)
    centres = rng.uniform(0, 60, (10000, 3)).astype(np.float32)
    radii = rng.uniform(0.5, 1.5, 10000).astype(np.float32)
    broadphase = Broadphase()
    i, _ = broadphase.pairs(centres, radii)
    assert 7000 < len(i) < 10000
    assert broadphase.tests < 20 * len(i)  # not n^2 / 2 = 5e7


def test_all_spheres_at_one_point_and_a_wide_sparse_world() -> None:
    broadphase = Broadphase()
    assert len(broadphase.pairs(np.zeros((40, 3), np.float32), np.zeros(40, np.float32))[0]) \
        == 40 * 39 // 2
    rng = np.random.default_rng(4)
    centres = rng.uniform(-1e6, 1e6, (500, 3)).astype(np.float32)
    centres[:10] = 0.5 * np.arange(10)[:, None]  # a small cluster in the wide world
    radii = np.full(500, 0.3, np.float32)
    assert found_pairs(broadphase, centres, radii) == brute_pairs(centres, radii)


def test_expand_ranges_is_repeat() -> None:
    first = np.array([5, 7, 9, 11])
    start = np.array([100, 0, 50, 3])
    count = np.array([2, 0, 3, 1])
    a, b = expand_ranges(first, start, count)
    assert a.tolist() == [5, 5, 9, 9, 9, 11]
    assert b.tolist() == [100, 101, 50, 51, 52, 3]
    assert expand_ranges(first, start, np.zeros(4, int))[0].tolist() == []


def test_each_neighbour_row_finds_the_pair_straddling_its_cell_corner() -> None:
    """Rows are grid cells in (y, z) of a side just over the largest diameter (1 here, with an
    anchor sphere at the origin fixing the grid). Per row a sphere looks in its own row after
    it and in four rows above it: +y, -y+z, +z, +y+z. Per row, a scene of its own (small: a
    wide one gets coarser cells) with a pair straddling the cell edge or corner between the
    two rows 0.85 apart (radii 0.5: overlapping), and a pair 1.02 apart (not)."""
    corner = 2.0 * (1 + 1e-6)  # a cell boundary in y and z: two cells from the anchor's
    steps = {"same": ((-1, 0, 0), (1, 0, 0)), "+y": ((0, -1, 0), (0, 1, 0)),
             "-y+z": ((0, 1, -1), (0, -1, 1)), "+z": ((0, 0, -1), (0, 0, 1)),
             "+y+z": ((0, -1, -1), (0, 1, 1))}
    for name, (a, b) in steps.items():
        centres = [(0.0, 0.0, 0.0)]
        for x, apart in ((0.5, 0.85), (2.5, 1.02)):
            half = apart / 2 / np.sqrt(np.count_nonzero(a))
            base = np.array([x, corner, corner])
            centres += [tuple(base + half * np.array(a)), tuple(base + half * np.array(b))]
        points = np.array(centres, np.float32)
        radii = np.full(len(points), 0.5, np.float32)
        expected = brute_pairs(points, radii)
        assert (1, 2) in expected and (3, 4) not in expected, name  # as constructed
        assert found_pairs(Broadphase(), points, radii) == expected, name
        assert found_pairs(Broadphase(), points[::-1].copy(), radii) == {
            (4 - j, 4 - i) for i, j in expected}, name
