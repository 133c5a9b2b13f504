"""walk_level: a capsule character walks through a level built from boxes.

    sinewy run examples/walk_level.py --headless --frames 360 --record build/walk_level.gif
    sinewy run examples/walk_level.py                      # in a window (needs a display)

The level is a floor, a 30 degree ramp up to a platform, a flight of 0.2 m steps, a 60 degree
ramp too steep to climb and a wall at an angle. Each box is drawn as a scaled cube, and the
same cube triangles, placed the same way, make one static ``TriangleMesh`` (its BVH built
once). A ``CharacterControllers`` of one capsule walks a scripted route through it in UPDATE:
the game's own system adds gravity while it is in the air and a jump at the top, and the
controller sweeps, slides, steps and snaps (where a wall blocks the way, the walker goes on to
the next point).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from sinewy.collision.controller import CharacterControllers
from sinewy.collision.mesh import TriangleMesh
from sinewy.collision.sphere import model_positions
from sinewy.core.app import App, Stage
from sinewy.core.math import quat_from_axis_angle, quat_mul, quat_rotate
from sinewy.render.camera import Camera3D, spawn_camera
from sinewy.render.graphics import GameObject
from sinewy.render.material import Material
from sinewy.render.model import Model

GRAVITY = 9.81
SPEED = 4.0  # m/s
JUMP = 4.0  # m/s up
RADIUS, HEIGHT = 0.35, 1.6
# the level: (centre, half extents, degrees about z, degrees about y, colour)
BOXES = [
    ((0, -0.5, 0), (12, 0.5, 12), 0, 0, (0.42, 0.44, 0.4)),  # floor
    ((-2.4, 0.9, -4), (3.5, 0.25, 1.5), 30, 0, (0.75, 0.55, 0.3)),  # 30 degree ramp
    ((3.2, 1.25, -4), (2.5, 1.25, 1.5), 0, 0, (0.6, 0.6, 0.65)),  # its platform, 2.5 m up
    *(((-4 + 0.6 * i, 0.1 * (i + 1), 3), (0.3, 0.1 * (i + 1), 1.2), 0, 0, (0.5, 0.6, 0.8))
      for i in range(5)),  # 0.2 m steps, up to 1 m
    ((4.5, 1.2, 3.5), (2.2, 0.2, 1.5), 60, 0, (0.8, 0.3, 0.3)),  # 60 degrees: too steep
    ((7, 1, -0.5), (0.2, 1, 2.5), 0, 40, (0.35, 0.5, 0.35)),  # a wall at an angle
]
# the route: the character walks to each point in turn (x, z)
ROUTE = [(-6, 3), (1, 3), (1, -1), (8.5, 0.5), (6, -2), (-7, -4), (4, -4)]


@dataclass
class Walker:
    """The scene's state: the controller, the level, the route and the vertical speed."""

    chars: CharacterControllers
    level: TriangleMesh
    body: GameObject
    next_point: int = 0
    blocked: int = 0  # frames without getting nearer the point (a wall in the way)
    vertical: float = 0.0
    highest: float = 0.0
    jumps: int = 0
    log: list[tuple[float, ...]] = field(default_factory=list)


def _rotation(z_degrees: float, y_degrees: float) -> np.ndarray:
    """The quaternion (x, y, z, w) of turning about z, then about y."""
    qz = quat_from_axis_angle(np.float32([0, 0, 1]), np.float32(np.radians(z_degrees)))
    qy = quat_from_axis_angle(np.float32([0, 1, 0]), np.float32(np.radians(y_degrees)))
    return quat_mul(qy, qz)


def build_level(app: App | None) -> TriangleMesh:
    """Draw the boxes (when given an App) and make the collision mesh of their cubes."""
    cube = Model.cube(2.0)  # corners at +-1: scaled by the half extents
    corners = model_positions(cube).astype(np.float64)
    triangles = np.asarray(cube.indices, np.int64).reshape(-1, 3)
    positions, faces = [], []
    for centre, half, z_degrees, y_degrees, colour in BOXES:
        turn = np.tile(_rotation(z_degrees, y_degrees), (len(corners), 1))
        placed = quat_rotate(turn, (corners * half).astype(np.float32)) + centre
        faces.append(triangles + sum(len(p) for p in positions))
        positions.append(placed)
        if app is not None:
            GameObject(app, cube, Material(color=colour), position=centre,
                       rotation=_rotation(z_degrees, y_degrees), scale=half)
    return TriangleMesh(np.concatenate(positions), np.concatenate(faces), name="level")


def setup(app: App) -> None:
    """Spawn the level, the character and the camera, and add the systems."""
    spawn_camera(app, Camera3D(clear_color=(0.55, 0.7, 0.85, 1.0)),
                 position=(0.0, 9.0, 11.0), target=(0.5, 0.0, -0.5))
    level = build_level(app)
    start = ROUTE[0]
    chars = CharacterControllers([(start[0], 0.02, start[1])], radius=RADIUS, height=HEIGHT,
                                 step_height=0.3, max_slope=45)
    body = GameObject(app, Model.sphere(0.5), Material(color=(0.95, 0.8, 0.2)),
                      scale=(2 * RADIUS, HEIGHT, 2 * RADIUS))
    walker = Walker(chars, level, body)
    app.insert_resource(walker)
    app.add_system(walk, Stage.UPDATE)
    app.add_system(report, Stage.SHUTDOWN)


def walk(app: App) -> None:
    """UPDATE: head for the next point of the route; gravity and a jump are this game's own."""
    walker = app.resource(Walker)
    chars, dt = walker.chars, app.time.fixed_dt
    here = chars.positions[0]
    target = np.array(ROUTE[walker.next_point % len(ROUTE)], float)
    to = target - here[[0, 2]]
    if np.linalg.norm(to) < 0.3 or walker.blocked > 30:  # there, or stuck: the next point
        walker.next_point, walker.blocked = walker.next_point + 1, 0
    direction = to / max(np.linalg.norm(to), 1e-9)
    if chars.grounded[0]:
        walker.vertical = 0.0
        if walker.next_point % len(ROUTE) == len(ROUTE) - 1 and here[1] > 2:  # on the platform
            walker.vertical, walker.jumps = JUMP, walker.jumps + 1
    else:
        walker.vertical -= GRAVITY * dt
    step = np.array([direction[0] * SPEED * dt, walker.vertical * dt, direction[1] * SPEED * dt])
    chars.move(walker.level, step[None, :])
    feet = chars.positions[0]
    nearer = np.linalg.norm(target - feet[[0, 2]]) < np.linalg.norm(to) - 0.25 * SPEED * dt
    walker.blocked = 0 if nearer else walker.blocked + 1
    walker.highest = max(walker.highest, float(feet[1]))
    walker.log.append((*feet.tolist(), float(chars.grounded[0])))
    walker.body.transform.position = feet + np.array([0, HEIGHT / 2, 0])


def report(app: App) -> None:
    """SHUTDOWN: say what the walk did."""
    walker = app.resource(Walker)
    x, y, z = walker.chars.positions[0]
    print(f"walk_level: {app.time.frame} frames, at ({x:.2f}, {y:.2f}, {z:.2f}), highest "
          f"{walker.highest:.2f} m, route point {walker.next_point}, jumps {walker.jumps}, "
          f"grounded {bool(walker.chars.grounded[0])}")
