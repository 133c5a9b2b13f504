"""The asset server: ``.snw`` files loaded once per path and shared by every instance.

``AssetServer.load(path)`` gives a ``LoadedAsset``: the mapped ``Asset`` and its meshes ready for
drawing (``MeshData``, whose GPU buffers are made once per context), plus a ``derived`` dict in
which other plugins keep what they compute once per asset (the animation plugin's packed skin
stream, say). Relative paths are looked up by ``resolve_asset_path``, and a missing file is an
error that says where it looked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sinewy.core.assets import Asset, load_asset
from sinewy.render.submesh import MeshData


class AssetNotFoundError(FileNotFoundError):
    """An asset path that names no file in any of the folders searched."""


def resolve_asset_path(path: str | Path, folders: Sequence[str | Path]) -> Path:
    """The file ``path`` names: itself when absolute, else the first ``folder / path`` that is a
    file (``folders`` in order: the game's folder, then the working directory, say)."""
    path = Path(path)
    if path.is_absolute():
        candidates = [path]
    else:
        candidates = [Path(folder).absolute() / path for folder in folders]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    looked = ", ".join(str(c) for c in candidates) or "(no folders to look in)"
    raise AssetNotFoundError(f"asset {str(path)!r} not found: looked at {looked}")


@dataclass(eq=False)
class LoadedAsset:
    """One loaded file: its path, the ``Asset``, a ``MeshData`` per mesh, and ``derived``
    (what plugins compute once per asset, by key)."""

    path: Path
    asset: Asset
    meshes: list[MeshData]
    derived: dict[str, Any] = field(default_factory=dict)


class AssetServer:
    """Resource: loads each asset file once. ``folders`` are searched in order for relative
    paths (after those a caller passes, such as its own folder)."""

    def __init__(self, folders: Sequence[str | Path] = ()) -> None:
        self.folders = [Path(folder) for folder in folders]
        self._loaded: dict[Path, LoadedAsset] = {}

    def __len__(self) -> int:
        return len(self._loaded)

    def load(self, path: str | Path, *, folders: Sequence[str | Path] = ()) -> LoadedAsset:
        """The asset at ``path`` (a relative one looked up in ``folders``, then the server's
        ``folders``, then the working directory), read the first time it is asked for."""
        resolved = resolve_asset_path(path, [*folders, *self.folders, Path.cwd()])
        loaded = self._loaded.get(resolved)
        if loaded is None:
            asset = load_asset(resolved)
            loaded = LoadedAsset(resolved, asset, [MeshData(mesh) for mesh in asset.meshes])
            self._loaded[resolved] = loaded
        return loaded
