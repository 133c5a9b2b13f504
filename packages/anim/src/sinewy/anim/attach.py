"""In an App with the render plugin: attachments (an entity following a node of a character,
with an offset) and root motion given to the characters' ``Transform``s.

    sword = app.spawn(Transform(), Submesh(...), Collider(...))
    attach(hero, sword, "hand_r", position=(0, 0.05, 0))

An attached entity's ``Transform`` becomes a child of the character's root transform and takes
the node's model-space pose times the offset each frame (after the animation system), so it is
drawn and collided like any other entity. A ``GraphPlayer`` with root motion in the App's
``PoseBatch`` moves each character's ``Transform`` by its ``root_delta`` (scaled and turned by
the transform), in the same stage. When the character's file is reloaded (a watching App) an
attachment follows the node of that name of its new Animator.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import esper
import numpy as np
from sinewy.core.app import App, Order, Stage
from sinewy.core.math import quat_mul, quat_rotate, trs_compose, trs_decompose
from sinewy.core.watch import watch_file
from sinewy.render.transform import Transform

from .animator import Animator
from .batch import PoseBatch
from .player import GraphPlayer
from .rootmotion import yaw_quat
from .spawn import AssetInstance


@dataclass(eq=False)
class Attachment:
    """``follower`` placed at node ``node`` of ``animator`` times ``offset`` (4x4)."""

    animator: Animator
    node: int
    offset: np.ndarray
    follower: Transform


class Attachments(list):
    """Resource: every ``Attachment`` of the App, followed each frame."""


def attach(instance: AssetInstance, follower: int | Transform, node: str, *,
           position: Sequence[float] = (0.0, 0.0, 0.0),
           rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
           scale: Sequence[float] | float = 1.0) -> Attachment:
    """Make ``follower`` (an entity with a ``Transform``, or the transform) follow node
    ``node`` of the animated ``instance`` with the offset ``position``/``rotation``/``scale``
    (in the node's frame)."""
    app = instance.app
    if instance.animator is None:
        raise ValueError(f"attach: {instance.loaded.path.name} is not animated: attach to "
                         "its node entities' transforms instead")
    names = list(instance.loaded.asset.nodes.names)
    if node not in names:
        raise KeyError(f"attach: {instance.loaded.path.name}: no node {node!r}")
    if not isinstance(follower, Transform):
        with app.use_world():
            follower = esper.component_for_entity(follower, Transform)
    instance.transform.add_child(follower)
    scale = np.full(3, scale, np.float32) if np.isscalar(scale) else scale
    offset = trs_compose(np.float32(position), np.float32(rotation), np.float32(scale))
    made = Attachment(instance.animator, names.index(node), offset, follower)
    if not app.has_resource(Attachments):
        app.insert_resource(Attachments())
    app.resource(Attachments).append(made)
    place(made)
    watch_file(app, instance.loaded.path, lambda _path: follow_reloaded(made, instance, node),
               what="attachment")
    return made


def follow_reloaded(attachment: Attachment, instance: AssetInstance, node: str) -> None:
    """After ``instance`` was reloaded (a watching App): follow node ``node`` of its new
    Animator (the root node where the new file has no such node)."""
    names = list(instance.loaded.asset.nodes.names)
    attachment.animator = instance.animator
    attachment.node = names.index(node) if node in names else 0


def place(attachment: Attachment) -> None:
    """Put the follower where its node is now."""
    matrix = attachment.animator.world[attachment.node] @ attachment.offset
    t, r, s = trs_decompose(matrix)
    follower = attachment.follower
    follower.position, follower.rotation, follower.scale = t, r, s


def follow(app: App) -> None:
    """ANIMATION, after the poses: root motion to the transforms, then every attachment."""
    batch = app.resource(PoseBatch)
    moving = [d for d in batch.drivers if isinstance(d, GraphPlayer) and
              d.graph.root_motion is not None]
    if moving:
        with app.use_world():
            transforms = {id(a): t for _, (a, t) in esper.get_components(Animator, Transform)}
        for player in moving:
            for index, animator in enumerate(player.animators):
                transform = transforms.get(id(animator))
                if transform is not None:
                    move(transform, player.root_delta[index])
    if app.has_resource(Attachments):
        for attachment in app.resource(Attachments):
            place(attachment)


def move(transform: Transform, delta: np.ndarray) -> None:
    """Move ``transform`` by a root motion ``delta`` (model-space dx, dy, dz, dyaw)."""
    rotation = transform.rotation
    step = quat_rotate(rotation, transform.scale * np.float32(delta[:3]))
    transform.position = transform.position + step
    transform.rotation = quat_mul(rotation, yaw_quat(delta[3]))


def install(app: App) -> None:
    """The follow system, after the animation system."""
    app.add_system(follow, Stage.ANIMATION, order=Order.LATE)
