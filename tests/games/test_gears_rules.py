"""sinewy gears' rules without a window or GL: the level's floors are where the level says,
the moving platforms carry a robot standing on them (the lift up to the tower, the shuttle
across), and the camera's sphere cast stops it in front of a wall. The expected heights and
places are worked out here from the platforms' numbers, not by the game's code."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from gears.bodies import Bodies, make_bodies, move_bodies
from gears.level import Level, build_level

DT = 1 / 60


class Stub:
    """What ``move_bodies`` reads of an App: its resources and the fixed step."""

    def __init__(self, *resources) -> None:
        self.resources = {type(r): r for r in resources}
        self.time = SimpleNamespace(fixed_dt=DT)

    def resource(self, kind):
        return self.resources[kind]


def world(feet: tuple[float, float, float]) -> tuple[Stub, Bodies, Level]:
    level = build_level(None)
    instances = [SimpleNamespace(transform=SimpleNamespace(position=None, rotation=None))]
    bodies = make_bodies(instances, np.array([feet], float))
    return Stub(bodies, level), bodies, level


def lift_top(t: float) -> float:
    """The lift's top at time t: its centre eases from -0.17 to 3.35 and back in 9 s."""
    return -0.17 + (3.35 + 0.17) * (0.5 - 0.5 * math.cos(2 * math.pi * t / 9.0)) + 0.15


def test_robots_stand_on_the_floors_the_level_builds() -> None:
    # in the middle of a 0.6 m step (its top 6 steps of 0.275 m up), the capsule's bottom
    # sphere (radius 0.38) rests on the edge of the next step, 0.3 m away and 0.275 m higher
    on_step = 0.275 * 7 + math.sqrt(0.38 ** 2 - 0.3 ** 2) - 0.38
    # (x, z, expected floor): the ground, the plateau, the terrace, the tower, a step
    for x, z, floor in ((0, 9, 0.0), (9, -9, 2.0), (-9, -9, 2.2), (9, 9, 3.5),
                        (-2.5, -9, on_step)):
        app, bodies, _ = world((x, floor + 0.5, z))
        for _ in range(60):
            move_bodies(app)
        assert bodies.chars.grounded[0], (x, z)
        assert bodies.feet[0][1] == pytest.approx(floor, abs=0.03), (x, z)


def test_the_lift_carries_a_robot_up_to_the_tower() -> None:
    app, bodies, level = world((4.6, 0.05, 9.0))
    heights = []
    for _ in range(int(4.5 / DT)):  # half a period: from the ground to the top
        move_bodies(app)
        heights.append((level.time, float(bodies.feet[0][1])))
    for t, y in heights[60::30]:  # once it has landed on the lift
        assert y == pytest.approx(lift_top(t), abs=0.06), t
    assert heights[-1][1] > 3.3 and bodies.chars.grounded[0]
    x, _, z = bodies.feet[0]
    assert math.hypot(x - 4.6, z - 9.0) < 0.05  # it rose straight up


def test_the_shuttle_carries_a_robot_across() -> None:
    app, bodies, level = world((-9.0, 2.3, -2.6))  # on the shuttle at its start
    for _ in range(int(5.0 / DT)):  # half a period: to the pad's side
        move_bodies(app)
    shuttle_z = -2.6 + 9.2 * (0.5 - 0.5 * math.cos(2 * math.pi * level.time / 10.0))
    assert bodies.chars.grounded[0]
    assert bodies.feet[0][1] == pytest.approx(2.2, abs=0.03)
    assert bodies.feet[0][2] == pytest.approx(shuttle_z, abs=0.05)
    assert bodies.feet[0][2] > 6.0
