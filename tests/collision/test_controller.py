"""The character controller on a built course: a flat floor, 30 and 60 degree ramps, steps of
0.2 m and 0.5 m, a wall at an angle, a corridor narrower than the capsule and 20 m/s, each with
its expected outcome, walked the way a game does (gravity and jumping in its own system)."""

from __future__ import annotations

import numpy as np
import pytest
from course import Level, rotation_y
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.collision.controller import CharacterControllers
from sinewy.collision.mesh import MeshError, TriangleMesh
from test_mesh import SAMPLES, ref_segment_distance

DT = 1 / 60
GRAVITY = 9.81
RADIUS, HEIGHT = 0.4, 1.8


def walk(level, starts, velocity, frames, *, jump_at=None, **settings):
    """Walk characters from ``starts`` at ``velocity`` (m/s, horizontal) for ``frames``;
    gravity pulls while not grounded, a jump at frame ``jump_at``. Returns the controllers and
    every frame's positions."""
    mesh = TriangleMesh(*level.arrays())
    chars = CharacterControllers(starts, radius=RADIUS, height=HEIGHT, **settings)
    vy = np.zeros(len(chars))
    track = []
    for frame in range(frames):
        vy = np.where(chars.grounded, 0.0, vy - GRAVITY * DT)
        if jump_at is not None and frame == jump_at:
            vy = np.where(chars.grounded, 5.0, vy)
        step = np.tile(np.asarray(velocity, float) * DT, (len(chars), 1))
        step[:, 1] = vy * DT
        chars.move(mesh, step)
        track.append(chars.positions.copy())
    return chars, np.array(track)


def test_flat_floor_lands_walks_and_stands():
    chars, track = walk(Level().floor(), [(0, 1.0, 0)], (2, 0, 0), 90)
    assert chars.grounded[0]
    assert chars.floor_normal[0] == pytest.approx((0, 1, 0))
    assert 0 <= chars.positions[0, 1] < 0.03  # on the floor, within skin
    assert track[-1, 0, 0] - track[30, 0, 0] == pytest.approx(2 * 59 * DT, abs=0.02)
    assert chars.floor_triangle[0] >= 0


def test_climbs_a_30_degree_ramp_along_it():
    chars, track = walk(Level().floor().ramp(30, 1), [(0, 0.02, 0)], (3, 0, 0), 90)
    x, y = track[-1, 0, 0], track[-1, 0, 1]
    assert x > 3  # it got well up the ramp
    # the bottom sphere rests on the slab's top face (0.25 above its axis, so the face meets
    # the floor 0.25 sin 30 before x = 1), its centre RADIUS / cos 30 above the face
    a = np.radians(30)
    top = np.tan(a) * (x - (1 - 0.25 * np.sin(a))) + RADIUS * (1 / np.cos(a) - 1)
    assert y == pytest.approx(top, abs=0.05)
    assert chars.grounded[0]
    assert np.degrees(np.arccos(chars.floor_normal[0, 1])) == pytest.approx(30, abs=0.5)


def test_stops_at_a_60_degree_ramp_and_slides_down_it():
    chars, track = walk(Level().floor().ramp(60, 1), [(0, 0.02, 0)], (3, 0, 0), 60)
    assert track[-1, 0, 1] < 0.05 and track[-1, 0, 0] < 1.2  # it did not climb
    # dropped onto the steep face, gravity slides it back down to the floor
    on_slope = (2.0, 2.6, 0)
    chars, track = walk(Level().floor().ramp(60, 1), [on_slope], (0, 0, 0), 120)
    assert track[-1, 0, 1] < 0.05 and track[-1, 0, 0] < 1.0
    assert chars.grounded[0] and chars.floor_normal[0, 1] == pytest.approx(1)


def test_steps_up_0_2_m_but_not_0_5_m():
    chars, track = walk(Level().floor().step(0.2, 1), [(0, 0.02, 0)], (3, 0, 0), 60)
    assert track[-1, 0, 0] > 2 and track[-1, 0, 1] == pytest.approx(0.2, abs=0.03)
    assert chars.grounded[0]
    chars, track = walk(Level().floor().step(0.5, 1), [(0, 0.02, 0)], (3, 0, 0), 60)
    assert track[-1, 0, 0] < 1 - RADIUS + 0.02 and track[-1, 0, 1] < 0.05


def test_walks_down_a_step_snapped_to_the_floor():
    chars, track = walk(Level().floor().step(0.2, 1), [(3, 0.22, 0)], (-3, 0, 0), 60)
    assert track[-1, 0, 1] < 0.05 and chars.grounded[0]
    assert chars.grounded.all()
    assert (track[20:, 0, 1] >= -1e-6).all()


def test_slides_along_a_wall_at_45_degrees():
    wall = Level().floor().box((3, 1, 0), (0.1, 1, 5), rotation_y(45))
    chars, track = walk(wall, [(0, 0.02, 0)], (3, 0, 0), 90)
    # the wall's plane: x + z = 3 * ... ; through (3, 0) with normal (cos45, 0, -sin45)
    normal = np.array([np.cos(np.radians(45)), 0, -np.sin(np.radians(45))])
    side = (track[:, 0] - (3, 0, 0)) @ normal
    assert (side <= -(0.1 + RADIUS) + 0.02).all()  # never into the wall
    assert track[-1, 0, 2] > 1  # it slid along it
    assert chars.grounded[0]


def test_does_not_fit_a_corridor_narrower_than_the_capsule():
    corridor = Level().floor().box((3, 1, 0.7), (2, 1, 0.4)).box((3, 1, -0.7), (2, 1, 0.4))
    _, track = walk(corridor, [(0, 0.02, 0)], (3, 0, 0), 60)
    # stopped at the mouth (gap 0.6 < 0.8), touching the corners at x = 1, z = +-0.3
    assert track[-1, 0, 0] == pytest.approx(1 - np.sqrt(RADIUS**2 - 0.3**2), abs=0.02)
    wide = Level().floor().box((3, 1, 0.9), (2, 1, 0.4)).box((3, 1, -0.9), (2, 1, 0.4))
    _, track = walk(wide, [(0, 0.02, 0)], (3, 0, 0), 60)
    assert track[-1, 0, 0] > 2.5  # a gap of 1.0 lets it through


def test_no_tunnelling_at_20_metres_per_second():
    thin = Level().floor().box((5, 1, 0), (0.005, 1, 3))
    _, track = walk(thin, [(0, 0.02, 0)], (20, 0, 0), 40)
    assert (track[:, 0, 0] <= 5 - RADIUS).all()
    mesh = TriangleMesh(*thin.arrays())
    one = CharacterControllers([(0, 0.02, 0)], radius=RADIUS, height=HEIGHT)
    one.move(mesh, [(20, 0, 0)])  # a whole second in one move
    assert one.positions[0, 0] <= 5 - RADIUS


def test_jump_leaves_and_lands():
    chars, track = walk(Level().floor(), [(0, 0.02, 0)], (0, 0, 0), 120, jump_at=10)
    peak = track[:, 0, 1].max()
    assert peak == pytest.approx(5.0**2 / (2 * GRAVITY), abs=0.1)
    assert chars.grounded[0] and track[-1, 0, 1] < 0.03


def test_many_characters_are_deterministic_and_independent():
    level = Level().floor().ramp(30, 1).step(0.2, -12)
    starts = [(0, 0.02, z) for z in np.linspace(-2, 2, 5)] + [(-3, 0.02, 0)]
    _, first = walk(level, starts, (3, 0, 0), 40)
    _, again = walk(level, starts, (3, 0, 0), 40)
    assert np.array_equal(first, again)  # bit for bit, for replays
    _, alone = walk(level, starts[:1], (3, 0, 0), 40)
    assert np.allclose(alone[:, 0], first[:, 0], atol=1e-9)


def test_bad_settings_are_refused_by_name():
    with pytest.raises(MeshError, match="max_slope"):
        CharacterControllers([(0, 0, 0)], max_slope=95)
    with pytest.raises(MeshError, match="height"):
        CharacterControllers([(0, 0, 0)], radius=1, height=1)
    with pytest.raises(MeshError, match="displacement"):
        CharacterControllers([(0, 0, 0)]).move(TriangleMesh(*Level().floor().arrays()),
                                               [(np.inf, 0, 0)])


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**31))
def test_random_levels_never_hold_a_character_inside_or_let_it_through(seed):
    """Random boxes, random moves up to 20 m/s: after every move the capsule is outside every
    triangle (plain-numpy distance, all triangles), and one that started on one side of a thin
    wall never ends on the other."""
    rng = np.random.default_rng(seed)
    level = Level().floor(10).box((0, 1.5, 0), (0.01, 1.5, 6))  # the thin wall at x = 0
    for _ in range(5):
        level.box(rng.uniform((-6, 0, -6), (6, 0.6, 6)), rng.uniform(0.1, 1.5, 3),
                  rotation_y(rng.uniform(0, 90)))
    positions, triangles = level.arrays()
    tris = positions[triangles]
    mesh = TriangleMesh(positions, triangles)
    chars = CharacterControllers([(-3, 4, rng.uniform(-3, 3))], radius=RADIUS, height=HEIGHT)
    spacing = (HEIGHT - 2 * RADIUS) / (SAMPLES - 1)
    for _ in range(25):
        move = rng.normal(0, 1, 3) * rng.uniform(0, 20 / 60)
        move[1] -= 0.1
        chars.move(mesh, move[None, :])
        p, q = chars.segments()
        gap = ref_segment_distance(p, q, tris).min()
        assert gap >= RADIUS - spacing / 2 - 1e-4, gap
        assert chars.positions[0, 0] <= -0.01 - RADIUS + 1e-6  # never through the wall
