"""The camera: it follows the hero from behind and above, orbits with the mouse (or the orbit
keys) and is sphere-cast from the hero's head towards where it wants to be, so it stops in
front of a wall rather than looking through it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sinewy.core import App
from sinewy.input import Actions, InputState
from sinewy.render import Camera3D, Transform, spawn_camera
from sinewy.render.camera import look_rotation

from .level import Level

DISTANCE = 6.5  # m behind the hero's head
HEAD = 1.5  # m above the feet: what the camera looks at
PROBE = 0.3  # the radius of the sphere cast
MOUSE_TURN = 0.006  # radians per pixel of mouse motion
KEY_TURN = 2.0  # rad/s with the orbit keys
PITCH_RANGE = (-0.15, 1.2)
SKY = (0.46, 0.62, 0.85)  # the clear colour; the fog fades into it


@dataclass
class CameraRig:
    """Resource: the camera entity and its orbit (yaw about y, pitch above the horizon)."""

    entity: int
    yaw: float = 0.0
    pitch: float = 0.45
    distance: float = DISTANCE  # this frame's, after the sphere cast
    focus: np.ndarray | None = None  # the point looked at, eased towards the hero's head

    def ground_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The horizontal forward and right of the view (the controls' frame)."""
        forward = np.array([-math.sin(self.yaw), 0.0, -math.cos(self.yaw)])
        right = np.array([math.cos(self.yaw), 0.0, -math.sin(self.yaw)])
        return forward, right

    def offset(self) -> np.ndarray:
        """The unit vector from the focus to where the camera wants to be."""
        c = math.cos(self.pitch)
        return np.array([math.sin(self.yaw) * c, math.sin(self.pitch),
                         math.cos(self.yaw) * c])


def spawn_rig(app: App) -> CameraRig:
    camera = Camera3D(fov_y=math.radians(60), near=0.1, far=120.0, clear_color=(*SKY, 1.0))
    rig = CameraRig(spawn_camera(app, camera, position=(0, 4, 16), target=(0, 1, 0)))
    app.insert_resource(rig)
    return rig


def orbit(app: App) -> None:
    """UPDATE: turn the orbit by the mouse's motion, the orbit keys and the right stick."""
    rig, actions = app.resource(CameraRig), app.resource(Actions)
    dt = app.time.fixed_dt
    dx, dy = app.resource(InputState).cursor_delta  # per frame: a share of it per step
    share = MOUSE_TURN / max(app.time.frame_steps, 1)
    rig.yaw -= dx * share
    rig.pitch += dy * share
    rig.yaw += actions.axis("orbit_right", "orbit_left") * KEY_TURN * dt
    look_x, look_y = actions.vector("look")  # the right stick, as the mouse turns
    rig.yaw -= look_x * KEY_TURN * dt
    rig.pitch += look_y * KEY_TURN * dt
    rig.pitch = min(max(rig.pitch, PITCH_RANGE[0]), PITCH_RANGE[1])
    rig.yaw = (rig.yaw + math.pi) % (2 * math.pi) - math.pi


def follow(app: App, feet: np.ndarray) -> None:
    """Place the camera behind the point above ``feet``, as far as the level lets it."""
    rig, level = app.resource(CameraRig), app.resource(Level)
    head = np.add(feet, (0.0, HEAD, 0.0))
    rig.focus = head if rig.focus is None else rig.focus + (head - rig.focus) * 0.25
    motion = rig.offset() * DISTANCE
    hit = level.mesh.sphere_cast(rig.focus[None], PROBE, motion[None])
    reach = float(hit.fraction[0]) if hit.hit[0] else 1.0
    wanted = max(reach * DISTANCE - 0.05, 0.4)
    # pull in at once (never through a wall), ease back out
    ease = rig.distance + (wanted - rig.distance) * 0.1
    rig.distance = wanted if wanted < rig.distance else ease
    eye = rig.focus + rig.offset() * rig.distance
    transform = app.get(rig.entity, Transform)
    transform.position = eye
    transform.rotation = look_rotation(eye, rig.focus)
