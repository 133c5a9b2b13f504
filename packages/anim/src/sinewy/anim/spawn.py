"""``spawn_asset``: one call puts a ``.snw`` asset into an App.

The file is loaded once per path (the ``AssetServer`` resource); every instance shares its data
and GPU buffers. An instance is a root entity with a ``Transform`` (where it stands) and:

- for an animated asset (with skins, clips or blend shapes): an ``Animator`` over its node
  hierarchy (the skeleton) and ``SkinnedMeshes``; each mesh is skinned into the App's skinned
  stream every frame and drawn by one ``Submesh`` entity per submesh under the root;
- for a static asset: an entity with a ``Transform`` per node, parented as in the file (the rest
  pose), and a ``Submesh`` entity per submesh under its mesh's node.

A relative path is found by ``App.resolve_path``: the asset server's folders, then the game's
folder (``App.game_dir``; under ``sinewy run``, the game module's).
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import esper
import numpy as np
from sinewy.core.app import App
from sinewy.render.assets import AssetServer, LoadedAsset
from sinewy.render.material import Material
from sinewy.render.submesh import Submesh, VertexSlot
from sinewy.render.transform import Transform

from .animator import Animator
from .clips import AnimError
from .drawing import SkinnedDrawing
from .stream import SkinnedMeshes, skinned_meshes


@dataclass(eq=False)
class AssetInstance:
    """What ``spawn_asset`` made: the ``root`` entity and its ``transform``, the ``animator``
    (None for a static asset), the node entities by name (static assets) and every entity."""

    app: App
    loaded: LoadedAsset
    root: int
    transform: Transform
    animator: Animator | None
    nodes: dict[str, int] = field(default_factory=dict)
    entities: list[int] = field(default_factory=list)

    def node_world(self, name: str) -> np.ndarray:
        """The world matrix of node ``name`` in the last frame (an animated node's pose
        included): attach things to a hand or a weapon bone with it."""
        names = self.loaded.asset.nodes.names
        if name not in names:
            raise KeyError(unknown_node(self.loaded.path.name, name, names))
        if self.animator is None:
            with self.app.use_world():
                return esper.component_for_entity(self.nodes[name], Transform).world
        return self.transform.world @ self.animator.world[names.index(name)]

    def despawn(self) -> None:
        """Remove every entity of this instance from the App."""
        for entity in reversed(self.entities):
            self.app.despawn(entity)
        self.entities.clear()


def spawn_asset(app: App, path: str | Path, *, position: Sequence[float] = (0.0, 0.0, 0.0),
                rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
                scale: Sequence[float] | float = 1.0, clip: str | int | None = None,
                time: float = 0.0, speed: float = 1.0, loop: bool = True,
                parent: Transform | None = None, material: Material | None = None,
                ) -> AssetInstance:
    """Spawn the asset at ``path`` at ``position``/``rotation``/``scale`` (under ``parent``):
    an animated one plays ``clip`` (a name, a unique part of one, or an index; None: the rest
    pose) from ``time`` at ``speed``. ``material`` replaces every submesh's material."""
    if not app.has_resource(AssetServer):
        app.insert_resource(AssetServer())
    server = app.resource(AssetServer)
    loaded = server.load(app.resolve_path(path, shipped=server.folders, what="asset"))
    asset = loaded.asset
    if not asset.meshes:
        raise AnimError(f"{loaded.path}: the asset has no meshes to draw")
    root = Transform(position, rotation, scale)
    if parent is not None:
        parent.add_child(root)
    animated = bool(asset.skins or asset.clips
                    or any(mesh.morph_targets is not None for mesh in asset.meshes))
    animator = None
    if animated:
        animator = Animator.for_asset(asset, clip, time=time, speed=speed, loop=loop)
    elif clip is not None:
        raise AnimError(f"{loaded.path}: clip {clip!r} given, but the asset has no clips")
    instance = AssetInstance(app, loaded, 0, root, animator)
    if animated:
        if not app.has_resource(SkinnedDrawing):
            app.insert_resource(SkinnedDrawing())
        slots = [VertexSlot(app.resource(SkinnedDrawing)) for _ in asset.meshes]
        instance.root = app.spawn(root, animator, SkinnedMeshes(loaded, animator, slots))
        instance.entities.append(instance.root)
        holders = [root] * len(asset.meshes)
    else:
        instance.root = app.spawn(root)
        instance.entities.append(instance.root)
        holders = _spawn_nodes(instance)
        slots = [None] * len(asset.meshes)
    meshes = skinned_meshes(loaded) if animated else loaded.meshes
    for index, mesh in enumerate(meshes):
        for part in range(len(mesh.parts)):
            chosen = material or loaded.material(index, part)
            place = Transform()
            holders[index].add_child(place)
            instance.entities.append(app.spawn(place, Submesh(mesh, part, chosen, slots[index])))
    return instance


def _spawn_nodes(instance: AssetInstance) -> list[Transform]:
    """Entities for the static asset's nodes under the root; the Transform holding each mesh."""
    nodes = instance.loaded.asset.nodes
    transforms: list[Transform] = []
    for index, name in enumerate(nodes.names):
        transform = Transform(nodes.translation[index], nodes.rotation[index], nodes.scale[index])
        parent = int(nodes.parents[index])
        (instance.transform if parent < 0 else transforms[parent]).add_child(transform)
        transforms.append(transform)
        entity = instance.app.spawn(transform)
        instance.nodes.setdefault(name, entity)
        instance.entities.append(entity)
    return [transforms[mesh.node] for mesh in instance.loaded.asset.meshes]


def unknown_node(file: str, name: str, names: list[str], shown: int = 64) -> str:
    """``file`` has no node ``name``: the closest names, then every name (past ``shown``, how
    many more)."""
    close = difflib.get_close_matches(name, names, n=3)
    hint = f"did you mean {', '.join(map(repr, close))}? " if close else ""
    more = f", and {len(names) - shown} more" if len(names) > shown else ""
    return (f"{file}: no node {name!r} ({hint}its {len(names)} nodes: "
            f"{', '.join(names[:shown])}{more})")
