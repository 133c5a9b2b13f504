"""root_walk: RobotExpressive walking with root motion, moving forward along a straight line by
the distance its clip travels, its feet planted.

    sinewy run examples/root_walk.py --headless --frames 125 --size 320x240 --record out.gif

The robot (../shared/assets/gltf/threejs/RobotExpressive.glb, CC0, converted once into the
viewer's cache as ``sinewy view`` does) plays its Walking clip. The clip is "in place" (the
feet slide back under a body that stays), so ``with_travel`` first puts the travel back on the
armature's root bone: at each frame the foot that slides back the most carries the body, so
the root moves forward by as much as that foot slides back. The graph's ``RootMotion`` on the
root bone then takes the travel out of the pose and moves the robot's ``Transform`` by it each
frame. With ``SINEWY_EXAMPLE_TRACE=1`` each frame prints ``trace: frame clip-time x z left-foot
right-foot`` (the Transform's place and each foot's in the world, x z;
tests/examples/test_anim_gifs.py).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from sinewy.anim import spawn_asset
from sinewy.anim.clips import find_clip
from sinewy.anim.graph import ClipNode, Graph, RootMotion
from sinewy.anim.player import GraphPlayer
from sinewy.anim.viewer import snw_for
from sinewy.core.app import App, Order, Stage
from sinewy.core.assets import TRANSLATION, Clip, Nodes
from sinewy.core.assets.clipcodec import ClipKeys
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.tracks import DecodedClip
from sinewy.render import Camera3D, GameObject, Material, Model, Transform, spawn_camera

ROBOT = Path(__file__).resolve().parents[2] / "shared/assets/gltf/threejs/RobotExpressive.glb"
ROOT = "Bone"  # the armature's root bone: the body's parent and the feet's (IK targets)
FEET = ("Foot.L", "Foot.R")  # the root's children of these names (the foot bones share them)
START_Z = -6.0  # where the walk starts (m, as glTF); it goes along +z
CAMERA, LOOK = np.array([7.5, 2.6, START_Z]), np.array([-7.5, -0.4, 1.2])  # follows
FPS = 25  # recorded GIFs at 4 cs a frame stay small


def foot_nodes(nodes: Nodes) -> list[int]:
    """The feet's IK targets: the children of the root bone named ``FEET``."""
    names, root = list(nodes.names), list(nodes.names).index(ROOT)
    return [next(i for i, name in enumerate(names) if name == foot and nodes.parents[i] == root)
            for foot in FEET]


def pose_at_frames(clip: DecodedClip, nodes: Nodes) -> np.ndarray:
    """The clip's model-space matrices ``(F, N, 4, 4)`` at each of its sample frames (the rest
    pose where it has no track)."""
    frames = np.arange(round(clip.duration * clip.sample_rate) + 1, dtype=np.float64)[:, None]
    local = [np.repeat(np.asarray(a, np.float32)[None], len(frames), axis=0)
             for a in (nodes.translation, nodes.rotation, nodes.scale)]
    for keys, target in zip(clip.channels, local, strict=True):
        if len(keys):
            target[:, keys.nodes] = keys.sample(keys.seek(frames), frames)
    return world_matrices(trs_compose(*local), nodes.parents, nodes.levels)


def with_travel(clip: Clip, nodes: Nodes) -> DecodedClip:
    """The in-place walk with its travel put back as a translation track of the root bone
    (which the clip leaves at rest), keyed at every frame: each frame, the foot that slides
    back (-z: the robot faces +z) the most carries the body, which moves by as much as that
    foot slides (on the ground plane); the other foot swings forward."""
    root = list(nodes.names).index(ROOT)
    world = pose_at_frames(DecodedClip.from_clip(clip), nodes)
    feet = world[:, foot_nodes(nodes)][:, :, :3, 3]  # (F, 2 feet, xyz)
    slide = np.diff(feet[:, :, [0, 2]], axis=0)
    planted = slide[:, :, 1].argmin(axis=1)  # the foot sliding back (-z) the most
    travel = np.zeros((len(world), 3))
    travel[1:, [0, 2]] = np.cumsum(-slide[np.arange(len(planted)), planted], axis=0)
    parent = world[0, nodes.parents[root], :3, :3].astype(np.float64)  # at rest, as RootMotion
    root_keys = np.zeros((len(travel), 4), np.float32)
    root_keys[:, :3] = nodes.translation[root] + np.linalg.solve(parent, travel.T).T
    keys = clip.decode()
    added = ClipKeys(node=np.append(keys.node, root), channel=np.append(keys.channel, TRANSLATION),
                     key_offset=np.append(keys.key_offset, keys.key_offset[-1] + len(travel)),
                     frames=np.concatenate([keys.frames, np.arange(len(travel))]),
                     values=np.concatenate([keys.values, root_keys]))
    return DecodedClip.from_keys(f"{clip.name} (travelling)", float(clip.duration),
                                 float(clip.sample_rate), added)


def setup(app: App) -> None:
    """The robot walking with root motion, a stripe along its line, tiles to step on, a camera
    that follows."""
    app.time.fixed_dt = 1 / FPS
    camera = spawn_camera(app, Camera3D(clear_color=(0.13, 0.15, 0.2, 1.0), far=100.0),
                          position=CAMERA, target=CAMERA + LOOK)
    GameObject(app, Model.plane(60.0), Material(color=(0.42, 0.44, 0.4)))
    GameObject(app, Model.cube(1.0), Material(color=(0.85, 0.8, 0.3)), position=(0, 0.005, 4.0),
               scale=(0.08, 0.01, 28.0))  # the straight line
    for z in np.arange(-10.0, 18.01, 1.0):  # tiles every unit beside it
        GameObject(app, Model.cube(1.0), Material(color=(0.3, 0.32, 0.3)),
                   position=(1.4, 0.006, z), scale=(0.5, 0.012, 0.5))
    robot = spawn_asset(app, snw_for(ROBOT), position=(0.0, 0.0, START_Z))
    nodes = robot.loaded.asset.nodes
    walk = with_travel(find_clip(robot.loaded.asset.clips, "Walking"), nodes)
    graph = Graph(ClipNode(walk), root_motion=RootMotion(ROOT, axes="xz", yaw=False))
    player = GraphPlayer.in_app(app, graph, [robot])
    feet = foot_nodes(nodes)
    trace = bool(os.environ.get("SINEWY_EXAMPLE_TRACE"))

    def show(app: App) -> None:
        """ANIMATION, after root motion moved the Transform: the camera follows; the trace."""
        place = np.asarray(robot.transform.position, np.float64)
        app.get(camera, Transform).position = CAMERA + np.array([0.0, 0.0, place[2] - START_Z])
        if trace:
            steps = place + robot.animator.world[feet, :3, 3]
            print("trace:", app.time.frame, f"{player.times[0, 0]:.6f}",
                  *(f"{v:.6f}" for v in (place[0], place[2], *steps[:, [0, 2]].ravel())))

    def report(app: App) -> None:
        """SHUTDOWN: how far the robot went, and how straight."""
        place = robot.transform.position
        print(f"root_walk: {app.time.frame} frames, walked {place[2] - START_Z:.3f} m along z, "
              f"{place[0] * 1000:.1f} mm off the line")

    app.add_system(show, Stage.ANIMATION, order=Order.LAST)
    app.add_system(report, Stage.SHUTDOWN)
