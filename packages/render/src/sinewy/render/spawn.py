"""``spawn_asset``: one call puts a static ``.snw`` asset into an App (sinewy-anim's
``spawn_asset`` extends it to animated ones).

The file is loaded once per path (the ``AssetServer`` resource); every instance shares its data
and GPU buffers. An instance is a root entity with a ``Transform`` (where it stands, and any
extra ``components``: ``DespawnOnExit``, game tags), an entity with a ``Transform`` per node,
parented as in the file, and a ``Submesh`` entity per submesh under its mesh's node. Despawning
the root (``app.despawn(instance.root)``) despawns them all.

A relative path is found once, by ``App.resolve_path``: the asset server's folders, then the
game's folder (``App.game_dir``; under ``sinewy run``, the game module's).

In a watching App (``sinewy run --watch``) an instance is made again when its file changes
(``respawn_on_change``): its root keeps its entity, ``Transform`` and components; the entities
below are spawned anew from the reloaded asset, and what the game attached under a node moves
to the new node of that name (or the root).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from sinewy.core.app import App
from sinewy.core.assets import Asset
from sinewy.core.errors import SinewyError
from sinewy.core.watch import watch_file
from sinewy.render.assets import AssetServer, LoadedAsset
from sinewy.render.material import Material
from sinewy.render.submesh import MeshData, Submesh, VertexSlot
from sinewy.render.transform import Transform


class SpawnError(SinewyError, ValueError):
    """An asset that cannot be spawned so (no meshes, or animated without the anim plugin)."""


@dataclass(eq=False)
class AssetInstance:
    """What ``spawn_asset`` made: the ``root`` entity and its ``transform``, the ``animator``
    (None for a static asset), the node entities by name (static assets) and every entity."""

    app: App
    loaded: LoadedAsset
    root: int
    transform: Transform
    animator: Any = None
    nodes: dict[str, int] = field(default_factory=dict)
    entities: list[int] = field(default_factory=list)

    def node_world(self, name: str) -> np.ndarray:
        """The world matrix of node ``name`` in the last frame (an animated node's pose
        included): attach things to a hand or a weapon bone with it."""
        names = self.loaded.asset.nodes.names
        if name not in names:
            raise KeyError(unknown_node(self.loaded.path.name, name, names))
        if self.animator is None:
            return self.app.get(self.nodes[name], Transform).world
        return self.transform.world @ self.animator.world[names.index(name)]

    def despawn(self) -> None:
        """Remove every entity of this instance from the App."""
        for entity in reversed(self.entities):
            self.app.despawn(entity)
        self.entities.clear()


def animated(asset: Asset) -> bool:
    """Whether ``asset`` moves: skins, clips or blend shapes."""
    return bool(asset.skins or asset.clips
                or any(mesh.morph_targets is not None for mesh in asset.meshes))


def load_for(app: App, path: str | Path) -> LoadedAsset:
    """The asset at ``path`` from the App's ``AssetServer`` (inserted if missing), its path
    resolved once against the App's folders; ``SpawnError`` when it has no meshes."""
    if not app.has_resource(AssetServer):
        app.insert_resource(AssetServer())
    with app.use_world():  # App.current() resolves the path: the server's folders, game_dir
        loaded = app.resource(AssetServer).load(path)
    if not loaded.asset.meshes:
        raise SpawnError(f"{loaded.path}: the asset has no meshes to draw")
    return loaded


def root_transform(position: Sequence[float], rotation: Sequence[float],
                   scale: Sequence[float] | float, parent: Transform | None) -> Transform:
    """The Transform of an instance's root (under ``parent`` when given)."""
    root = Transform(position, rotation, scale)
    if parent is not None:
        parent.add_child(root)
    return root


def spawn_submeshes(instance: AssetInstance, meshes: Sequence[MeshData],
                    holders: Sequence[Transform], slots: Sequence[VertexSlot | None],
                    material: Material | None) -> None:
    """A ``Submesh`` entity per submesh of each mesh, under its holder's Transform."""
    loaded = instance.loaded
    for index, mesh in enumerate(meshes):
        for part in range(len(mesh.parts)):
            chosen = material or loaded.material(index, part)
            place = Transform()
            holders[index].add_child(place)
            instance.entities.append(
                instance.app.spawn(place, Submesh(mesh, part, chosen, slots[index])))


def spawn_static(app: App, loaded: LoadedAsset, root: Transform, *,
                 material: Material | None = None, components: Iterable[Any] = ()
                 ) -> AssetInstance:
    """The node hierarchy and submeshes of a loaded static asset under ``root``."""
    instance = AssetInstance(app, loaded, app.spawn(root, *components), root)
    instance.entities.append(instance.root)
    spawn_nodes(instance, material)
    respawn_on_change(instance, lambda instance: spawn_nodes(instance, material))
    return instance


def spawn_nodes(instance: AssetInstance, material: Material | None) -> None:
    """The node entities and submeshes of a static instance under its root."""
    app, loaded, root = instance.app, instance.loaded, instance.transform
    nodes = loaded.asset.nodes
    transforms: list[Transform] = []
    for index, name in enumerate(nodes.names):
        transform = Transform(nodes.translation[index], nodes.rotation[index], nodes.scale[index])
        parent = int(nodes.parents[index])
        (root if parent < 0 else transforms[parent]).add_child(transform)
        transforms.append(transform)
        entity = app.spawn(transform)
        instance.nodes.setdefault(name, entity)
        instance.entities.append(entity)
    holders = [transforms[mesh.node] for mesh in loaded.asset.meshes]
    spawn_submeshes(instance, loaded.meshes, holders, [None] * len(holders), material)


def respawn_on_change(instance: AssetInstance, respawn: Callable[[AssetInstance], None]) -> None:
    """In a watching App: when the instance's file is reloaded, despawn its entities but the
    root and call ``respawn(instance)`` to make them again from the reloaded asset."""

    def rebuild(_path: Path) -> None:
        app = instance.app
        if not instance.entities or \
                app.get(instance.root, Transform, None) is not instance.transform:
            return  # despawned
        names = {id(app.get(entity, Transform)): name for name, entity in instance.nodes.items()}
        own = {id(app.get(entity, Transform)) for entity in instance.entities}
        attached = [(names.get(id(transform.parent)), transform)
                    for entity in instance.entities[1:]
                    for transform in list(app.get(entity, Transform).children())
                    if id(transform) not in own]
        for _, transform in attached:
            transform.detach()
        for entity in instance.entities[1:]:
            transform = app.get(entity, Transform, None)
            if transform is not None and transform.parent is instance.transform:
                transform.detach()
                app.despawn(entity)  # and the entities below it
        del instance.entities[1:]
        instance.nodes.clear()
        respawn(instance)
        for name, transform in attached:
            node = instance.nodes.get(name) if name is not None else None
            (instance.transform if node is None else app.get(node, Transform)).add_child(transform)

    watch_file(instance.app, instance.loaded.path, rebuild, what="asset instance")


def spawn_asset(app: App, path: str | Path, *, position: Sequence[float] = (0.0, 0.0, 0.0),
                rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
                scale: Sequence[float] | float = 1.0, parent: Transform | None = None,
                material: Material | None = None, components: Iterable[Any] = (),
                ) -> AssetInstance:
    """Spawn the static asset at ``path`` at ``position``/``rotation``/``scale`` (under
    ``parent``), its root carrying ``components`` too. ``material`` replaces every submesh's
    material. An animated asset is a ``SpawnError``: ``sinewy.anim.spawn_asset`` spawns it."""
    loaded = load_for(app, path)
    if animated(loaded.asset):
        raise SpawnError(f"{loaded.path}: the asset is animated (skins, clips or blend shapes): "
                         "spawn it with sinewy.anim.spawn_asset (the anim plugin)")
    root = root_transform(position, rotation, scale, parent)
    return spawn_static(app, loaded, root, material=material, components=components)


def unknown_node(file: str, name: str, names: list[str], shown: int = 64) -> str:
    """``file`` has no node ``name``: the closest names, then every name (past ``shown``, how
    many more)."""
    close = difflib.get_close_matches(name, names, n=3)
    hint = f"did you mean {', '.join(map(repr, close))}? " if close else ""
    more = f", and {len(names) - shown} more" if len(names) > shown else ""
    return (f"{file}: no node {name!r} ({hint}its {len(names)} nodes: "
            f"{', '.join(names[:shown])}{more})")
