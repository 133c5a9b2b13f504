"""``spawn_asset``: one call puts a ``.snw`` asset into an App, animated or static.

It extends sinewy-render's ``spawn_asset`` (``sinewy.render.spawn``), which spawns a static
asset (its node hierarchy and submeshes; see there for loading, paths and ``components``), to an
animated one (with skins, clips or blend shapes): a root entity with a ``Transform``, an
``Animator`` over its node hierarchy (the skeleton) and ``SkinnedMeshes``; each mesh is skinned
into the App's skinned stream every frame and drawn by one ``Submesh`` entity per submesh under
the root. Reloaded in a watching App (``respawn_on_change``), an animated instance gets a new
Animator that keeps the clip (by name, when the new file still has it), time, speed and loop,
and a graph player or IK pass driving it drives the new one (``GraphPlayer.replace``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import esper
from sinewy.core.app import App
from sinewy.render.material import Material
from sinewy.render.spawn import (
    AssetInstance,
    SpawnError,
    animated,
    load_for,
    respawn_on_change,
    root_transform,
    spawn_static,
    spawn_submeshes,
)
from sinewy.render.submesh import VertexSlot
from sinewy.render.transform import Transform

from .animator import Animator
from .clips import AnimError
from .drawing import SkinnedDrawing
from .stream import SkinnedMeshes, skinned_meshes

__all__ = ["AssetInstance", "spawn_asset"]


def spawn_asset(app: App, path: str | Path, *, position: Sequence[float] = (0.0, 0.0, 0.0),
                rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
                scale: Sequence[float] | float = 1.0, clip: str | int | None = None,
                time: float = 0.0, speed: float = 1.0, loop: bool = True,
                parent: Transform | None = None, material: Material | None = None,
                components: Iterable[Any] = (),
                ) -> AssetInstance:
    """Spawn the asset at ``path`` at ``position``/``rotation``/``scale`` (under ``parent``),
    its root carrying ``components`` too: an animated one plays ``clip`` (a name, a unique part
    of one, or an index; None: the rest pose) from ``time`` at ``speed``. ``material`` replaces
    every submesh's material."""
    try:
        loaded = load_for(app, path)
    except SpawnError as exc:
        raise AnimError(str(exc)) from None
    if not animated(loaded.asset):
        if clip is not None:
            raise AnimError(f"{loaded.path}: clip {clip!r} given, but the asset has no clips")
        root = root_transform(position, rotation, scale, parent)
        return spawn_static(app, loaded, root, material=material, components=components)
    animator = Animator.for_asset(loaded.asset, clip, time=time, speed=speed, loop=loop)
    root = root_transform(position, rotation, scale, parent)
    if not app.has_resource(SkinnedDrawing):
        app.insert_resource(SkinnedDrawing())
    instance = AssetInstance(app, loaded, app.spawn(root, *components), root, animator)
    instance.entities.append(instance.root)
    spawn_skinned(instance, material)
    respawn_on_change(instance, lambda instance: respawn_skinned(instance, material))
    return instance


def spawn_skinned(instance: AssetInstance, material: Material | None) -> None:
    """The instance's ``Animator`` and ``SkinnedMeshes`` on its root, and its submeshes."""
    app, loaded = instance.app, instance.loaded
    slots = [VertexSlot(app.resource(SkinnedDrawing)) for _ in loaded.asset.meshes]
    with app.use_world():  # components replace those of a reloaded instance
        esper.add_component(instance.root, instance.animator)
        esper.add_component(instance.root, SkinnedMeshes(loaded, instance.animator, slots))
    meshes = skinned_meshes(loaded)
    spawn_submeshes(instance, meshes, [instance.transform] * len(meshes), slots, material)


def respawn_skinned(instance: AssetInstance, material: Material | None) -> None:
    """An animated instance again from its reloaded asset: a new Animator playing the old
    one's clip (when a clip of that name is still there) at its time, speed and loop."""
    old, asset = instance.animator, instance.loaded.asset
    name = None if old.clip is None else old.clip.name
    kept = name if any(clip.name == name for clip in asset.clips) else None
    instance.animator = Animator.for_asset(asset, kept, time=old.time if kept else 0.0,
                                           speed=old.speed, loop=old.loop)
    drivers = [] if old._batch is None else list(old.batch.drivers)
    spawn_skinned(instance, material)
    for driver in drivers:  # a graph or an IK pass on it drives the new one
        driver.replace(old, instance.animator)
