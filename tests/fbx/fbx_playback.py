"""Test helpers: play a raw scene back (world = parent @ T @ R @ S, linear blend skinning over all
influences) and read the reference .obj frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from sinewy.fbx.scene import RawScene


def quat_matrices(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    m = np.empty((*x.shape, 3, 3))
    m[..., 0, 0] = 1 - 2 * (y * y + z * z)
    m[..., 0, 1] = 2 * (x * y - z * w)
    m[..., 0, 2] = 2 * (x * z + y * w)
    m[..., 1, 0] = 2 * (x * y + z * w)
    m[..., 1, 1] = 1 - 2 * (x * x + z * z)
    m[..., 1, 2] = 2 * (y * z - x * w)
    m[..., 2, 0] = 2 * (x * z - y * w)
    m[..., 2, 1] = 2 * (y * z + x * w)
    m[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def world_matrices(parents: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    local = np.zeros((len(parents), 4, 4))
    local[:, :3, :3] = quat_matrices(r) * np.asarray(s, dtype=np.float64)[:, None, :]
    local[:, :3, 3] = t
    local[:, 3, 3] = 1
    world = local.copy()
    for i, parent in enumerate(parents):
        if parent >= 0:
            world[i] = world[parent] @ local[i]
    return world


def posed_corners(raw: RawScene, mesh_index: int, world: np.ndarray) -> np.ndarray:
    """World positions (engine space) of every source polygon corner of one mesh."""
    mesh = raw.meshes[mesh_index]
    p = np.c_[mesh.positions.astype(np.float64), np.ones(len(mesh.positions))]
    skin = next((k for k in raw.skins if k.mesh == mesh_index), None)
    if skin is None:
        posed = p @ (world[mesh.node] @ mesh.geometry_to_node.astype(np.float64)).T
    else:
        palette = world[skin.bones] @ skin.inverse_bind.astype(np.float64)
        per_vertex = np.einsum("vm,vmij->vij", skin.weights.astype(np.float64),
                               palette[skin.joints])
        posed = np.einsum("vij,vj->vi", per_vertex, p)
    return posed[mesh.corner_vertices, :3]


def read_obj(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Per group name, the positions of every face corner in order; and the ufbx directives."""
    positions: list[list[float]] = []
    groups: dict[str, list[int]] = {}
    directives: dict[str, str] = {}
    current = "default"
    for line in path.read_text().splitlines():
        if line.startswith("# ufbx:"):
            key, _, value = line[len("# ufbx:"):].strip().partition("=")
            directives[key] = value
        elif line.startswith("v "):
            positions.append([float(x) for x in line.split()[1:4]])
        elif line.startswith(("g ", "o ")):
            current = line.split(maxsplit=1)[1].strip() if len(line.split()) > 1 else "default"
        elif line.startswith("f "):
            for corner in line.split()[1:]:
                groups.setdefault(current, []).append(int(corner.split("/")[0]) - 1)
    table = np.asarray(positions)
    return {name: table[idx] for name, idx in groups.items()}, directives
