"""``spawn_asset``: one call puts a ``.snw`` asset into an App, animated or static.

It extends sinewy-render's ``spawn_asset`` (``sinewy.render.spawn``), which spawns a static
asset (its node hierarchy and submeshes; see there for loading, paths and ``components``), to an
animated one (with skins, clips or blend shapes): a root entity with a ``Transform``, an
``Animator`` over its node hierarchy (the skeleton) and ``SkinnedMeshes``; each mesh is skinned
into the App's skinned stream every frame and drawn by one ``Submesh`` entity per submesh under
the root.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from sinewy.core.app import App
from sinewy.render.material import Material
from sinewy.render.spawn import (
    AssetInstance,
    SpawnError,
    animated,
    load_for,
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
    slots = [VertexSlot(app.resource(SkinnedDrawing)) for _ in loaded.asset.meshes]
    instance = AssetInstance(app, loaded, 0, root, animator)
    instance.root = app.spawn(root, animator, SkinnedMeshes(loaded, animator, slots),
                              *components)
    instance.entities.append(instance.root)
    meshes = skinned_meshes(loaded)
    spawn_submeshes(instance, meshes, [root] * len(meshes), slots, material)
    return instance
