"""The level, built from boxes in code: drawn as scaled cubes with ``PbrMaterial``s and made
into one collision ``TriangleMesh`` of the same cube triangles, placed the same way.

Floors at several heights (the ground, a plateau reached by a ramp, a terrace reached by
steps, a tower reached by a lift, a pad reached by a shuttle), low walls to jump and tall ones
to go round, and two moving platforms. The platforms are boxes of the same mesh: each step
moves their vertices and refits the tree (``TriangleMesh.refit``), and characters standing on
one are carried by its motion (``Level.carry``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sinewy.collision.mesh import TriangleMesh
from sinewy.collision.sphere import model_positions
from sinewy.core import App
from sinewy.core.math import quat_from_axis_angle, quat_mul, quat_rotate
from sinewy.render import PbrMaterial, Transform
from sinewy.render.graphics import GameObject
from sinewy.render.model import Model

HALF = 18.0  # the arena is 36 m square
TERRACE = 2.2  # the terrace's and the pad's height: the shuttle between them clears a robot
STEP = TERRACE / 8  # 0.275 m
MATERIALS = {
    "ground": PbrMaterial((0.09, 0.16, 0.07, 1.0), roughness=0.95),  # linear colours
    "wall": PbrMaterial((0.30, 0.22, 0.16, 1.0), roughness=0.8),
    "ramp": PbrMaterial((0.55, 0.20, 0.05, 1.0), roughness=0.7),
    "steps": PbrMaterial((0.08, 0.18, 0.50, 1.0), roughness=0.6),
    "stone": PbrMaterial((0.22, 0.22, 0.26, 1.0), roughness=0.85),
    "platform": PbrMaterial((0.90, 0.50, 0.04, 1.0), metallic=0.6, roughness=0.35),
}


@dataclass(frozen=True)
class Box:
    """A box: ``centre``, ``half`` extents, ``rotation`` (xyzw) and its material's name."""

    centre: tuple[float, float, float]
    half: tuple[float, float, float]
    material: str
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


def block(x0: float, x1: float, z0: float, z1: float, top: float, material: str,
          bottom: float = 0.0) -> Box:
    """An axis-aligned box over x0..x1, z0..z1 from ``bottom`` up to ``top``."""
    return Box(((x0 + x1) / 2, (bottom + top) / 2, (z0 + z1) / 2),
               ((x1 - x0) / 2, (top - bottom) / 2, (z1 - z0) / 2), material)


def ramp(low: tuple[float, float, float], high: tuple[float, float, float], width: float,
         material: str = "ramp", thickness: float = 0.3) -> Box:
    """A slab whose top runs from ``low`` up to ``high`` (the middle of each end)."""
    d = np.subtract(high, low, dtype=np.float64)
    run = math.hypot(d[0], d[2])
    pitch = math.atan2(d[1], run)  # about +x, lifting the slab's -z end
    yaw = math.atan2(-d[0], -d[2])  # turning its -z end towards the high end
    q = quat_mul(quat_from_axis_angle(np.float32([0, 1, 0]), np.float32(yaw)),
                 quat_from_axis_angle(np.float32([1, 0, 0]), np.float32(pitch)))
    normal = quat_rotate(q, np.float32([0, 1, 0]))
    centre = (np.add(low, high) / 2 - normal * thickness / 2).tolist()
    length = math.hypot(run, d[1])
    return Box(tuple(centre), (width / 2, thickness / 2, length / 2 + 0.05), material,
               tuple(q.tolist()))


def _boxes() -> list[Box]:
    wall = 0.4
    boxes = [
        block(-HALF, HALF, -HALF, HALF, 0.0, "ground", bottom=-1.0),
        *(block(*span, 1.6, "wall") for span in (
            (-HALF - wall, HALF + wall, -HALF - wall, -HALF), (-HALF - wall, HALF + wall, HALF,
                                                               HALF + wall),
            (-HALF - wall, -HALF, -HALF, HALF), (HALF, HALF + wall, -HALF, HALF))),
        block(4, 14, -14, -4, 2.0, "stone"),  # the plateau, north-east
        ramp((9, 0, 1.0), (9, 2.0, -4.0), 3.0),  # its ramp, from the south
        block(-14, -4, -14, -4, TERRACE, "stone"),  # the terrace, north-west
        *(block(-4 + 0.6 * (7 - i), -4 + 0.6 * (8 - i), -11, -7, STEP * (i + 1), "steps")
          for i in range(8)),  # its steps, from the east
        block(6, 12, 6, 12, 3.5, "stone"),  # the tower, south-east (the lift goes up)
        block(-12, -6, 8, 14, TERRACE, "stone"),  # the pad, south-west (the shuttle goes there)
        block(-1.5, 1.5, 3, 3.6, 2.2, "wall"),  # tall walls to go round
        block(-0.3, 0.3, -3, 1, 2.2, "wall"),
        block(-7, -3, 0.0, 0.4, 0.55, "wall"),  # a low wall to jump
        block(13, 13.8, -1, 3, 0.55, "wall"),
        block(2, 3, -16, -15, 1.2, "wall"),  # a pillar
    ]
    return boxes


@dataclass(frozen=True)
class Mover:
    """A moving platform: a box whose centre goes from ``start`` to ``end`` and back, once per
    ``period`` s (eased at the ends), after ``phase`` of a period."""

    box: Box
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    period: float
    phase: float = 0.0

    def at(self, t: float) -> np.ndarray:
        """The centre at time ``t``."""
        s = 0.5 - 0.5 * math.cos(2 * math.pi * (t / self.period + self.phase))
        return np.add(self.start, np.multiply(np.subtract(self.end, self.start), s))


# the lift's centre: its top just under the ground (not coplanar with it), at the tower's
LIFT_BOTTOM, LIFT_TOP = -0.17, 3.35
MOVERS = [
    Mover(Box((4.6, LIFT_BOTTOM, 9.0), (1.3, 0.15, 1.3), "platform"), (4.6, LIFT_BOTTOM, 9.0),
          (4.6, LIFT_TOP, 9.0), 9.0),  # the lift beside the tower
    Mover(Box((-9.0, TERRACE - 0.15, -2.6), (1.3, 0.15, 1.3), "platform"),
          (-9.0, TERRACE - 0.15, -2.6), (-9.0, TERRACE - 0.15, 6.6), 10.0),  # the shuttle
]


@dataclass
class Level:
    """Resource: the collision mesh, each box's vertex range, the drawn platforms."""

    mesh: TriangleMesh
    rest: np.ndarray  # every vertex at the platforms' start
    first_platform: int  # boxes from here on are the movers, in MOVERS order
    platforms: list[Transform] = field(default_factory=list)
    offsets: np.ndarray = field(default_factory=lambda: np.zeros((len(MOVERS), 3)))
    moved: np.ndarray = field(default_factory=lambda: np.zeros((len(MOVERS), 3)))
    time: float = 0.0  # seconds the platforms have moved

    def advance(self, dt: float) -> None:
        """One step of the platforms."""
        self.time += dt
        self.move_platforms(self.time)

    def box_of(self, triangle: np.ndarray) -> np.ndarray:
        """The box index of each mesh triangle (-1 for none)."""
        triangle = np.asarray(triangle)
        return np.where(triangle >= 0, self.mesh.source[np.maximum(triangle, 0)] // 12, -1)

    def move_platforms(self, t: float) -> None:
        """Place every platform at time ``t``: its drawn box and its triangles."""
        offsets = np.array([m.at(t) - m.start for m in MOVERS])
        self.moved = offsets - self.offsets
        self.offsets = offsets
        positions = self.rest.copy()
        for k, offset in enumerate(offsets):
            lo = (self.first_platform + k) * 24
            positions[lo:lo + 24] += offset
        for k, transform in enumerate(self.platforms):  # none when the level is not drawn
            transform.position = np.add(MOVERS[k].start, offsets[k])
        self.mesh.refit(positions)

    def carry(self, floor_triangle: np.ndarray) -> np.ndarray:
        """The horizontal motion of the platform under each character in the last step
        (zero off the platforms); the vertical is the controller's (snap and push-out)."""
        box = self.box_of(floor_triangle) - self.first_platform
        on = (box >= 0) & (box < len(MOVERS))
        carried = np.where(on[:, None], self.moved[np.clip(box, 0, len(MOVERS) - 1)], 0.0)
        carried[:, 1] = 0.0
        return carried


def build_level(app: App | None) -> Level:
    """Draw the boxes (when given an App) and make the collision mesh of their cubes."""
    cube = Model.cube(2.0)  # corners at +-1: scaled by the half extents
    corners = model_positions(cube).astype(np.float64)
    triangles = np.asarray(cube.indices, np.int64).reshape(-1, 3)
    assert len(corners) == 24 and len(triangles) == 12  # box_of and move_platforms rely on it
    statics = _boxes()
    boxes = statics + [m.box for m in MOVERS]
    positions, faces, platforms = [], [], []
    for index, box in enumerate(boxes):
        turn = np.tile(np.float32(box.rotation), (len(corners), 1))
        placed = quat_rotate(turn, (corners * box.half).astype(np.float32)) + box.centre
        faces.append(triangles + 24 * index)
        positions.append(placed.astype(np.float64))
        if app is not None:
            thing = GameObject(app, cube, MATERIALS[box.material], position=box.centre,
                               rotation=box.rotation, scale=box.half)
            if index >= len(statics):
                platforms.append(thing.transform)
    rest = np.concatenate(positions)
    mesh = TriangleMesh(rest.copy(), np.concatenate(faces), name="gears level")
    return Level(mesh, rest, len(statics), platforms)
