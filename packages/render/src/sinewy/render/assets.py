"""The asset server: ``.snw`` files loaded once per path and shared by every instance.

``AssetServer.load(path)`` gives a ``LoadedAsset``: the mapped ``Asset`` and its meshes ready for
drawing (``MeshData``, whose GPU buffers are made once per context), plus a ``derived`` dict in
which other plugins keep what they compute once per asset (the animation plugin's packed skin
stream, say). A relative path is found by ``sinewy.core.app.resolve_path`` (the server's
``folders``, then the game's folder); a missing file is an error that says where it looked.

``LoadedAsset.material(mesh, part)`` is the ``PbrMaterial`` a submesh draws with: its slot's
asset material (``PbrMaterial.from_data``), made once per asset with each image it uses decoded
once into a ``Texture``, so every instance shares them (and their GPU textures, made once per
context). An image over the pixel budget (``MAX_IMAGE_PIXELS``, from its header) or of another
size than its record states is a warning, and the materials using it go without it.

In a watching App (``sinewy run --watch``) a changed file is read again into the same
``LoadedAsset`` (``AssetServer.reload``), and the instances spawned from it are made again
(``sinewy.render.spawn``).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sinewy.core.app import App, resolve_path
from sinewy.core.assets import Asset, load_asset
from sinewy.core.watch import watch_file
from sinewy.render.material import Texture, TextureError
from sinewy.render.pbr import DEFAULT_PBR_MATERIAL, PbrMaterial
from sinewy.render.submesh import MeshData


@dataclass(eq=False)
class LoadedAsset:
    """One loaded file: its path, the ``Asset``, a ``MeshData`` per mesh, and ``derived``
    (what plugins compute once per asset, by key)."""

    path: Path
    asset: Asset
    meshes: list[MeshData]
    derived: dict[str, Any] = field(default_factory=dict)
    _materials: list[PbrMaterial] | None = field(default=None, repr=False)

    def material(self, mesh: int, part: int) -> PbrMaterial:
        """The material of submesh ``part`` of mesh ``mesh``: its slot's asset material, a
        white rough non-metal where the slot has none."""
        submeshes = self.asset.meshes[mesh].submeshes
        if not 0 <= part < len(submeshes):
            raise IndexError(f"{self.path.name}: mesh {mesh} has submeshes 0..{len(submeshes) - 1}"
                             f", not {part}")
        ids = self.asset.meshes[mesh].material_ids
        slot = int(submeshes[part][2])
        row = -1 if ids is None or not 0 <= slot < len(ids) else int(ids[slot])
        return DEFAULT_PBR_MATERIAL if row < 0 else self.materials()[row]

    def materials(self) -> list[PbrMaterial]:
        """Every asset material as a ``PbrMaterial`` (made on first use, then shared)."""
        if self._materials is None:
            used = {index for data in self.asset.materials for index in (
                data.base_color_texture, data.metallic_roughness_texture, data.normal_texture,
                data.occlusion_texture, data.emissive_texture)
                if 0 <= index < len(self.asset.images)}
            images = [self._texture(index) if index in used else None
                      for index in range(len(self.asset.images))]
            made = []
            for index, data in enumerate(self.asset.materials):
                try:
                    made.append(PbrMaterial.from_data(data, images))
                except (TypeError, ValueError) as error:
                    raise ValueError(f"{self.path.name}: material {index} {data.name!r}: "
                                     f"{error}") from None
            self._materials = made
        return self._materials

    def _texture(self, index: int) -> Texture | None:
        image = self.asset.images[index]
        try:
            return Texture.from_encoded(image.data, name=f"{self.path.name}: image {index} "
                                        f"{image.name!r}", expected=(image.width, image.height))
        except TextureError as error:
            warnings.warn(f"{error}; the material shows its base colour", stacklevel=3)
            return None


class AssetServer:
    """Resource: loads each asset file once. ``folders`` are searched first for relative paths,
    then the game's folder (``App.resolve_path``)."""

    def __init__(self, folders: Sequence[str | os.PathLike[str]] = ()) -> None:
        self.folders = [Path(folder) for folder in folders]
        self._loaded: dict[Path, LoadedAsset] = {}

    def __len__(self) -> int:
        return len(self._loaded)

    def load(self, path: str | os.PathLike[str]) -> LoadedAsset:
        """The asset at ``path``, read the first time it is asked for; ``MissingFileError`` (a
        ``FileNotFoundError``) names every place it looked."""
        resolved = resolve_path(path, shipped=self.folders, what="asset").resolve()
        loaded = self._loaded.get(resolved)
        if loaded is None:
            asset = load_asset(resolved)
            loaded = LoadedAsset(resolved, asset, [MeshData(mesh) for mesh in asset.meshes])
            self._loaded[resolved] = loaded
            watch_file(App.current(), resolved, self.reload, what="asset")
        return loaded

    def reload(self, path: Path) -> LoadedAsset:
        """Read the loaded file ``path`` again into its ``LoadedAsset`` (the same object): the
        asset, its meshes and materials; ``derived`` starts empty. A file that does not load (or
        whose materials do not) raises and leaves the old one as it was."""
        asset = load_asset(path)
        fresh = LoadedAsset(path, asset, [MeshData(mesh) for mesh in asset.meshes])
        fresh.materials()
        loaded = self._loaded[path]
        loaded.asset, loaded.meshes, loaded._materials = fresh.asset, fresh.meshes, \
            fresh._materials
        loaded.derived.clear()
        return loaded
