"""Lights as components in physical units, a hemisphere sky, and the ``Lighting`` block that
``pbr.frag`` reads (one uniform buffer written once per frame).

A light is placed and aimed by its entity's Transform, shining down its -Z axis as a camera
looks (``spawn_light(app, light, position, target)``). ``SunLight`` (directional) gives
``illuminance`` in lux on a surface facing it; ``PointLight`` and ``SpotLight`` give
``intensity`` in candela, falling off with the inverse square of the distance (and smoothly to
zero at ``range``, when given). The ``Sky`` resource is the ambient light: radiance blended from
``ground`` (straight down) to ``sky`` (straight up). With no light component in the world the
``DirectionalLight`` resource lights the PBR materials, as a sun of illuminance ``pi * color``
(so that a white diffuse surface is as bright as the lit path draws it).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import esper
import moderngl
import numpy as np
from sinewy.render.camera import look_rotation
from sinewy.render.shadows import MAX_SHADOW_LAYERS
from sinewy.render.transform import Transform

if TYPE_CHECKING:
    from sinewy.core.app import App
    from sinewy.render.graphics import DirectionalLight

MAX_LIGHTS = 8  # as pbr.frag's MAX_LIGHTS
#: Rows (vec4) of the Lighting block after the lights, written by the shadow pass: name ->
#: (first row, rows); as pbr.frag's u_light_shadow, u_shadow_matrix, u_shadow_tile, u_shadow_bias
SHADOW_ROWS = {"light": (4 + 4 * MAX_LIGHTS, MAX_LIGHTS),
               "matrix": (4 + 5 * MAX_LIGHTS, 4 * MAX_SHADOW_LAYERS),
               "tile": (4 + 5 * MAX_LIGHTS + 4 * MAX_SHADOW_LAYERS, MAX_SHADOW_LAYERS),
               "bias": (4 + 5 * MAX_LIGHTS + 5 * MAX_SHADOW_LAYERS, MAX_SHADOW_LAYERS)}
_BLOCK_ROWS = 4 + 5 * MAX_LIGHTS + 6 * MAX_SHADOW_LAYERS
TONE_MAPPINGS = ("none", "neutral", "aces")  # index = pbr.frag's u_output.y
_KINDS = {"sun": 0.0, "point": 1.0, "spot": 2.0}


def _color(value: Sequence[float], what: str) -> tuple[float, float, float]:
    color = tuple(float(c) for c in value)
    if len(color) != 3 or not all(np.isfinite(color)) or min(color) < 0:
        raise ValueError(f"{what} {value!r}: expected 3 finite components >= 0")
    return color  # type: ignore[return-value]


def _positive(value: float, what: str) -> float:
    number = float(value)
    if not (np.isfinite(number) and number >= 0):
        raise ValueError(f"{what} {value!r}: expected a finite number >= 0")
    return number


@dataclass
class SunLight:
    """Component: a directional light of ``illuminance`` lux and linear ``color``; the first
    sun with ``shadows`` casts cascaded shadows."""

    illuminance: float = 3.0
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shadows: bool = True

    def __post_init__(self) -> None:
        self.illuminance = _positive(self.illuminance, "SunLight illuminance")
        self.color = _color(self.color, "SunLight color")


@dataclass
class PointLight:
    """Component: a light of ``intensity`` candela in every direction; ``range`` (world
    units, 0: unlimited) is where its light has faded to zero."""

    intensity: float = 10.0
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    range: float = 0.0

    def __post_init__(self) -> None:
        self.intensity = _positive(self.intensity, "PointLight intensity")
        self.color = _color(self.color, "PointLight color")
        self.range = _positive(self.range, "PointLight range")


@dataclass
class SpotLight:
    """Component: a point light limited to a cone down -Z: full inside ``inner_angle``,
    fading to nothing at ``outer_angle`` (radians from the axis, as glTF's spot); with
    ``shadows`` it casts them (a map of its own)."""

    intensity: float = 10.0
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    range: float = 0.0
    inner_angle: float = 0.0
    outer_angle: float = np.pi / 4
    shadows: bool = False

    def __post_init__(self) -> None:
        self.intensity = _positive(self.intensity, "SpotLight intensity")
        self.color = _color(self.color, "SpotLight color")
        self.range = _positive(self.range, "SpotLight range")
        self.inner_angle, self.outer_angle = float(self.inner_angle), float(self.outer_angle)
        if not 0 <= self.inner_angle < self.outer_angle <= np.pi / 2:
            raise ValueError(f"SpotLight angles {self.inner_angle!r}, {self.outer_angle!r}: "
                             "expected 0 <= inner_angle < outer_angle <= pi / 2")


@dataclass
class Sky:
    """Resource: the ambient light, linear radiance from straight up (``sky``) blended to
    straight down (``ground``), both times ``intensity``."""

    sky: tuple[float, float, float] = (0.30, 0.36, 0.45)
    ground: tuple[float, float, float] = (0.12, 0.10, 0.08)
    intensity: float = 1.0

    def __post_init__(self) -> None:
        self.sky = _color(self.sky, "Sky sky")
        self.ground = _color(self.ground, "Sky ground")
        self.intensity = _positive(self.intensity, "Sky intensity")


def spawn_light(app: App, light: SunLight | PointLight | SpotLight,
                position: Sequence[float] = (0.0, 0.0, 0.0),
                target: Sequence[float] | None = None) -> int:
    """A light entity with a Transform at ``position``, shining towards ``target`` when
    given."""
    rotation = (0.0, 0.0, 0.0, 1.0)
    if target is not None:
        forward = np.asarray(target, np.float64) - np.asarray(position, np.float64)
        up = (0.0, 1.0, 0.0) if abs(forward[1]) < 0.999 * np.linalg.norm(forward) else (
            0.0, 0.0, -1.0)
        rotation = look_rotation(position, target, up)
    return app.spawn(light, Transform(position, rotation))


@dataclass
class Output:
    """How linear radiance becomes the displayed colour and the fog: ``RenderSettings``
    fields, handed to the renderer (``Renderer.output``)."""

    exposure: float = 1.0
    tone_mapping: str = "neutral"
    fog_color: tuple[float, float, float] = (0.5, 0.6, 0.7)
    fog_density: float = 0.0

    def __post_init__(self) -> None:
        self.exposure = _positive(self.exposure, "RenderSettings exposure")
        if self.tone_mapping not in TONE_MAPPINGS:
            raise ValueError(f"RenderSettings tone_mapping {self.tone_mapping!r}: expected one "
                             f"of {TONE_MAPPINGS}")
        self.fog_color = _color(self.fog_color, "RenderSettings fog_color")
        self.fog_density = _positive(self.fog_density, "RenderSettings fog_density")


class Lighting:
    """Gathers the light components, the sky and the output settings into the ``Lighting``
    uniform block (binding 0) once per frame."""

    BINDING = 0

    def __init__(self) -> None:
        self.block = np.zeros((_BLOCK_ROWS, 4), np.float32)
        self.count = 0
        #: (slot, light, world matrix) of this frame's lights that cast shadows
        self.casters: list[tuple[int, object, np.ndarray]] = []
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Buffer]] = {}

    def gather(self, fallback: DirectionalLight, sky: Sky, output: Output) -> np.ndarray:
        """Fill ``block`` from the world's lights (the first ``MAX_LIGHTS``, in entity order;
        ``fallback`` when there are none), ``sky`` and ``output``, and ``casters``; returns
        it."""
        block = self.block
        block[:] = 0.0
        self.casters = []
        block[0, :3] = np.asarray(sky.sky) * sky.intensity
        block[1, :3] = np.asarray(sky.ground) * sky.intensity
        block[2] = (*output.fog_color, output.fog_density)
        colors, positions = block[4:4 + MAX_LIGHTS], block[4 + MAX_LIGHTS:4 + 2 * MAX_LIGHTS]
        directions = block[4 + 2 * MAX_LIGHTS:4 + 3 * MAX_LIGHTS]
        cones = block[4 + 3 * MAX_LIGHTS:4 + 4 * MAX_LIGHTS]
        found: list[tuple[int, object]] = []
        for kind in (SunLight, PointLight, SpotLight):
            found += esper.get_component(kind)
        found.sort(key=lambda item: item[0])
        count = min(len(found), MAX_LIGHTS)
        for i, (entity, light) in enumerate(found[:MAX_LIGHTS]):
            transform = esper.try_component(entity, Transform)
            world = np.eye(4) if transform is None else transform.world
            direction = -np.asarray(world[:3, 2], np.float64)
            directions[i, :3] = direction / max(float(np.linalg.norm(direction)), 1e-12)
            positions[i, :3] = world[:3, 3]
            if getattr(light, "shadows", False):
                self.casters.append((i, light, np.asarray(world, np.float64)))
            if isinstance(light, SunLight):
                colors[i] = (*(np.asarray(light.color) * light.illuminance), _KINDS["sun"])
            else:
                kind = "spot" if isinstance(light, SpotLight) else "point"
                colors[i] = (*(np.asarray(light.color) * light.intensity), _KINDS[kind])
                positions[i, 3] = light.range
                if isinstance(light, SpotLight):
                    outer, inner = np.cos(light.outer_angle), np.cos(light.inner_angle)
                    cones[i, :2] = outer, 1.0 / max(inner - outer, 1e-4)
        if not found:
            colors[0] = (*(np.pi * np.asarray(fallback.color)), _KINDS["sun"])
            directions[0, :3] = fallback.unit_direction()
            count = 1
        block[3] = (output.exposure, TONE_MAPPINGS.index(output.tone_mapping), count, 0.0)
        self.count = count
        return block

    def bind(self, ctx: moderngl.Context) -> None:
        """Write ``block`` to the uniform buffer of ``ctx`` and bind it."""
        cached = self._gpu.get(id(ctx))
        if cached is None or cached[0] is not ctx:
            cached = self._gpu[id(ctx)] = (ctx, ctx.buffer(reserve=self.block.nbytes,
                                                           dynamic=True))
        cached[1].write(self.block.tobytes())
        cached[1].bind_to_uniform_block(self.BINDING)

    def release(self, ctx: moderngl.Context) -> None:
        """Free the uniform buffer of ``ctx``."""
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()
