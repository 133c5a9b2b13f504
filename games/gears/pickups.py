"""The gears to collect: golden cogs spinning and bobbing over every floor of the level. The
hero picks one up by coming within reach of it; when all are taken they come back, with a
bonus."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sinewy.core import App
from sinewy.core.math import quat_from_axis_angle
from sinewy.render import PbrMaterial, Transform
from sinewy.render.graphics import GameObject
from sinewy.render.model import Model

from .bodies import HEIGHT, Bodies
from .hero import HERO
from .sounds import play
from .world import GEAR_POINTS, ROUND_BONUS, Game

# (x, y of the floor, z): the ground, the ramp and the plateau (2.0), the steps and the
# terrace (2.2), the tower (3.5, by the lift), the pad (2.2, by the shuttle)
SPOTS = [(0, 0, 6), (-2.5, 0, -3), (6, 0, -1), (14, 0, 8), (-14, 0, 4), (3, 0, 14),
         (-2, 0, -14), (15, 0, -15), (9, 1.0, -1.5), (9, 2.0, -9), (12, 2.0, -12),
         (-2.5, 1.65, -9), (-9, 2.2, -9), (-12, 2.2, -12), (9, 3.5, 9), (-9, 2.2, 11)]
HOVER = 0.9  # m above the floor
REACH = 1.0  # m from the hero's middle to a gear's centre
GOLD = PbrMaterial((1.0, 0.72, 0.2, 1.0), metallic=1.0, roughness=0.3,
                   emissive=(0.35, 0.22, 0.03))


def gear_model() -> Model:
    """A cog: four crossed bars (eight teeth) around a square hub, 0.5 m across."""
    cube = Model.cube(1.0)
    base_p, base_n, base_uv = _cube_arrays(cube)
    parts = [((0.5, 0.13, 0.1), 0.0), ((0.5, 0.13, 0.1), math.pi / 4),
             ((0.5, 0.13, 0.1), math.pi / 2), ((0.5, 0.13, 0.1), 3 * math.pi / 4),
             ((0.34, 0.34, 0.14), math.pi / 8)]
    positions, normals, uvs, indices = [], [], [], []
    for size, angle in parts:
        c, s = math.cos(angle), math.sin(angle)
        turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float32)
        indices.append(np.asarray(cube.indices) + len(positions) * len(base_p))
        positions.append((base_p * size) @ turn.T)
        normals.append(base_n @ turn.T)
        uvs.append(base_uv)
    return Model({"position": np.concatenate(positions), "normal": np.concatenate(normals),
                  "uv": np.concatenate(uvs)}, np.concatenate(indices).astype(np.uint32),
                 name="gear")


def _cube_arrays(cube: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The unit cube's positions, normals and uvs (from its interleaved vertices)."""
    layout = cube.layout
    data = np.asarray(cube.vertices, np.float32).reshape(cube.vertex_count, -1)
    out, at = {}, 0
    for key, width in layout.items():
        out[key] = data[:, at:at + width]
        at += width
    return out["position"], out["normal"], out["uv"]


@dataclass
class Gears:
    """Resource: each gear's Transform and whether it is there to take."""

    transforms: list[Transform]
    there: np.ndarray
    time: float = 0.0

    @property
    def centres(self) -> np.ndarray:
        return np.add(SPOTS, (0.0, HOVER, 0.0))

    def reset(self) -> None:
        self.there[:] = True


def spawn_gears(app: App) -> Gears:
    model = gear_model()
    transforms = [GameObject(app, model, GOLD, position=spot, scale=1.0).transform
                  for spot in np.add(SPOTS, (0.0, HOVER, 0.0))]
    gears = Gears(transforms, np.ones(len(SPOTS), bool))
    app.insert_resource(gears)
    return gears


def spin(app: App) -> None:
    """UPDATE: the gears turn and bob; taken ones are hidden under the floor."""
    gears = app.resource(Gears)
    gears.time += app.time.fixed_dt
    turn = quat_from_axis_angle(np.float32([0, 1, 0]), np.float32(gears.time * 2.5))
    centres = gears.centres
    for k, transform in enumerate(gears.transforms):
        bob = 0.12 * math.sin(gears.time * 3 + k)
        transform.position = centres[k] + (0.0, bob if gears.there[k] else -50.0, 0.0)
        transform.rotation = turn


def collect(app: App) -> None:
    """UPDATE (playing): gears within reach of the hero are taken."""
    gears, bodies, game = app.resource(Gears), app.resource(Bodies), app.resource(Game)
    middle = bodies.feet[HERO] + (0.0, HEIGHT / 2, 0.0)
    near = np.linalg.norm(gears.centres - middle, axis=1) < REACH
    taken = np.flatnonzero(near & gears.there)
    for _ in taken:
        game.add(GEAR_POINTS)
        play(app, "gear")
    gears.there[taken] = False
    if not gears.there.any():
        game.add(ROUND_BONUS)
        game.rounds += 1
        gears.reset()
        play(app, "cleared")
