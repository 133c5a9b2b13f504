"""hello_ecs: a small headless scene of the sinewy ECS.

    sinewy run examples/hello_ecs.py --headless --frames 120

A fountain of 1000 particles: esper entities (identity, a ``Name``, a ``Lifetime`` for some) whose
positions and velocities live in a ``particles`` table (numpy columns from the App's arena).
UPDATE systems integrate gravity and bounce off the floor for all rows at once, and despawn the
particles whose lifetime runs out (sending an ``Expired`` event); a RENDER system reports every
30 frames, and a SHUTDOWN system sums up.
"""

from __future__ import annotations

from dataclasses import dataclass

import esper
import numpy as np
from sinewy.core.app import App, Stage

COUNT = 1000
GRAVITY = np.float32(-9.81)
BOUNCE = np.float32(0.8)
COLUMNS = {"position": ((3,), np.float32), "velocity": ((3,), np.float32)}


@dataclass
class Name:
    text: str


@dataclass
class Lifetime:
    steps_left: int


@dataclass
class Expired:
    entity: int
    name: str


@dataclass
class Tally:
    expired: int = 0


def spawn(app: App) -> None:
    """STARTUP: the particles, every fourth one short-lived."""
    rng = np.random.default_rng(7)
    particles = app.table("particles", COLUMNS, capacity=COUNT)
    for i in range(COUNT):
        parts = [Name(f"particle-{i}")] + ([Lifetime(30 + 3 * i % 60)] if i % 4 == 0 else [])
        particles.add(
            app.spawn(*parts),
            position=(0.0, 1.0, 0.0),
            velocity=(rng.normal(0, 1.5), rng.uniform(4, 8), rng.normal(0, 1.5)),
        )
    app.insert_resource(Tally())
    systems = sum(len(app.systems(stage)) for stage in Stage)
    print(f"hello_ecs: {len(particles)} entities in a table, {systems} systems (game and "
          f"plugins), fixed step {app.time.fixed_dt:.4f} s")


def fall(app: App) -> None:
    """UPDATE: gravity and the floor, for every particle at once."""
    particles = app.table("particles")
    dt = np.float32(app.time.fixed_dt)
    velocity, position = particles.velocity, particles.position
    velocity[:, 1] += GRAVITY * dt
    position += velocity * dt
    below = position[:, 1] < 0
    position[below, 1] *= -1
    velocity[below, 1] *= -BOUNCE


def age(app: App) -> None:
    """UPDATE: count lifetimes down; despawn the expired and tell the others."""
    for entity, (life, name) in esper.get_components(Lifetime, Name):
        life.steps_left -= 1
        if life.steps_left == 0:
            app.send(Expired(entity, name.text))
            app.despawn(entity)


def report(app: App) -> None:
    """RENDER: every 30 frames, a line about the scene."""
    app.resource(Tally).expired += len(app.read(Expired))
    if app.time.frame % 30 != 29:
        return
    particles = app.table("particles")
    heights = particles.position[:, 1]
    first = particles.position[0]
    print(f"frame {app.time.frame + 1:4d}: {len(particles)} particles "
          f"(expired {app.resource(Tally).expired}), mean height {heights.mean():.3f} m, "
          f"highest {heights.max():.3f} m, row 0 at ({first[0]:.3f}, {first[1]:.3f}, "
          f"{first[2]:.3f})")


def goodbye(app: App) -> None:
    """SHUTDOWN: the totals and a few positions."""
    particles = app.table("particles")
    time = app.time
    print(f"hello_ecs: {time.frame} frames, {time.step} fixed steps, {time.elapsed:.3f} s "
          f"simulated, {len(esper.get_component(Name))} entities left, "
          f"{app.resource(Tally).expired} expired")
    for row in range(3):
        entity = int(particles.entities[row])
        x, y, z = particles.position[row]
        name = esper.component_for_entity(entity, Name).text
        print(f"  {name} (entity {entity}, row {row}): ({x:.3f}, {y:.3f}, {z:.3f})")


def setup(app: App) -> None:
    app.add_system(spawn, Stage.STARTUP)
    app.add_system(fall, Stage.UPDATE)
    app.add_system(age, Stage.UPDATE)
    app.add_system(report, Stage.RENDER)
    app.add_system(goodbye, Stage.SHUTDOWN)


if __name__ == "__main__":
    demo = App(headless=True)
    setup(demo)
    demo.run(frames=120)
