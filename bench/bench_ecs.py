"""ECS benchmark: ``ecs.move.100k``.

100k entities, ``position += velocity * dt`` once per frame, through the App. sinewy: a system over
the columns of a ``Table`` (numpy rows from the App's arena). Baseline, in the same process: an
esper processor doing it per entity over dataclass components, run by the same App.
"""

from __future__ import annotations

from dataclasses import dataclass

import esper
import numpy as np
from _common import best_time, record
from sinewy.core.app import App

N = 100_000
FRAMES = 50  # frames per timing round


@dataclass(slots=True)
class Body:
    """Tag component: every moving entity is an esper entity."""


@dataclass(slots=True)
class Position:
    x: float
    y: float
    z: float


@dataclass(slots=True)
class Velocity:
    x: float
    y: float
    z: float


def start_values(n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(1)
    return (rng.uniform(-10, 10, (n, 3)).astype(np.float32),
            rng.uniform(-1, 1, (n, 3)).astype(np.float32))


def table_app(n: int) -> App:
    app = App(headless=True)
    bodies = app.table("bodies", {"position": ((3,), np.float32),
                                  "velocity": ((3,), np.float32)}, capacity=n)
    scratch = np.empty((n, 3), np.float32)
    positions, velocities = start_values(n)
    bodies.add_many([app.spawn(Body()) for _ in range(n)], position=positions,
                    velocity=velocities)

    def move(app: App) -> None:
        dt = np.float32(app.time.fixed_dt)
        step = np.multiply(bodies.velocity, dt, out=scratch[: len(bodies)])  # no temporaries
        np.add(bodies.position, step, out=bodies.position)

    app.add_system(move)
    app.startup()
    return app


class Move(esper.Processor):
    def process(self, dt: float) -> None:
        for _, (p, v) in esper.get_components(Position, Velocity):
            p.x += v.x * dt
            p.y += v.y * dt
            p.z += v.z * dt


def esper_app(n: int) -> App:
    app = App(headless=True)
    positions, velocities = start_values(n)
    with app.use_world():
        for p, v in zip(positions.tolist(), velocities.tolist(), strict=True):
            esper.create_entity(Body(), Position(*p), Velocity(*v))
        esper.add_processor(Move())
    app.add_system(lambda app: esper.process(app.time.fixed_dt))
    app.startup()
    return app


def per_frame_ms(app: App, frames: int, repeat: int) -> float:
    def run() -> None:
        for _ in range(frames):
            app.update()

    return best_time(run, repeat=repeat) / frames * 1e3


def check_same_motion() -> None:
    """Both versions move the bodies the same way (so the timing compares like with like)."""
    a, b = table_app(100), esper_app(100)
    for _ in range(10):
        a.update()
        b.update()
    with b.use_world():
        moved = np.array([[p.x, p.y, p.z] for _, p in esper.get_component(Position)])
    np.testing.assert_allclose(a.table("bodies").position, moved, rtol=1e-5, atol=1e-4)


def numpy_app(n: int) -> App:
    """The realistic best: the same system over two plain numpy arrays (no Table)."""
    app = App(headless=True)
    positions, velocities = start_values(n)
    scratch = np.empty((n, 3), np.float32)

    def move(app: App) -> None:
        step = np.multiply(velocities, np.float32(app.time.fixed_dt), out=scratch)
        np.add(positions, step, out=positions)

    app.add_system(move)
    app.startup()
    return app


def main() -> None:
    check_same_motion()
    sinewy = per_frame_ms(table_app(N), FRAMES, repeat=7)
    baseline = per_frame_ms(esper_app(N), 3, repeat=3)
    plain = per_frame_ms(numpy_app(N), FRAMES, repeat=7)
    params = {"entities": N, "frames_per_round": FRAMES, "goal_ms": 0.3}
    record("ecs.move.100k", sinewy, "ms", "esper processor per entity", baseline, params)
    record("ecs.move.100k.numpy", sinewy, "ms", "plain numpy arrays, same system", plain, params)


if __name__ == "__main__":
    main()
