"""The asset server: ``.snw`` files loaded once per path and shared by every instance.

``AssetServer.load(path)`` gives a ``LoadedAsset``: the mapped ``Asset`` and its meshes ready for
drawing (``MeshData``, whose GPU buffers are made once per context), plus a ``derived`` dict in
which other plugins keep what they compute once per asset (the animation plugin's packed skin
stream, say). A relative path is found by ``sinewy.core.app.resolve_path`` (the server's
``folders``, then the game's folder); a missing file is an error that says where it looked.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sinewy.core.app import resolve_path
from sinewy.core.assets import Asset, load_asset
from sinewy.render.submesh import MeshData


@dataclass(eq=False)
class LoadedAsset:
    """One loaded file: its path, the ``Asset``, a ``MeshData`` per mesh, and ``derived``
    (what plugins compute once per asset, by key)."""

    path: Path
    asset: Asset
    meshes: list[MeshData]
    derived: dict[str, Any] = field(default_factory=dict)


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
        return loaded
