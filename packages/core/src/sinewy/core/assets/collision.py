"""Collision meshes of an asset: the naming convention that picks them out of the meshes (with
their BVH built), and their checks (``validate.py`` calls these; the reader's input is
untrusted: every index, range and tree link is checked).

A mesh is collision-only when its name or its node's name ends in ``_collision`` or starts
with ``UCX_`` or ``COL_`` (case as written; Unreal's and common DCC conventions). Such meshes
are never drawn: ``split_collision_meshes`` moves them into ``Asset.collision_meshes``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..bvh import NODE, build_bvh
from . import validate as base
from .model import Asset, CollisionMesh

SUFFIX = "_collision"
PREFIXES = ("UCX_", "COL_")


def is_collision_name(name: str) -> bool:
    """Whether ``name`` marks a collision-only mesh or node."""
    return name.endswith(SUFFIX) or name.startswith(PREFIXES)


def split_collision_meshes(asset: Asset) -> Asset:
    """The asset with every mesh named (or on a node named) by the convention moved into
    ``collision_meshes``: its triangles in node space (``geometry_to_node`` applied), reordered
    by the BVH built over them. Skinned meshes and meshes with blend shapes stay (a collision
    mesh is static); skins are renumbered to the meshes that remain."""
    names = asset.nodes.names
    keep, moved = [], []
    for i, mesh in enumerate(asset.meshes):
        named = is_collision_name(mesh.name) or (
            0 <= mesh.node < len(names) and is_collision_name(names[mesh.node]))
        skinned = any(skin.mesh == i for skin in asset.skins)
        if named and not skinned and mesh.morph_targets is None:
            moved.append(_collision_mesh(mesh))
        else:
            keep.append(i)
    if not moved:
        return asset
    renumber = {old: new for new, old in enumerate(keep)}
    skins = [replace(skin, mesh=renumber[skin.mesh]) for skin in asset.skins]
    return replace(asset, meshes=[asset.meshes[i] for i in keep], skins=skins,
                   collision_meshes=[*asset.collision_meshes, *moved])


def _collision_mesh(mesh: Any) -> CollisionMesh:
    matrix = np.asarray(mesh.geometry_to_node, np.float64)
    positions = (np.asarray(mesh.positions, np.float64) @ matrix[:3, :3].T + matrix[:3, 3])
    positions = positions.astype(np.float32)
    triangles = np.asarray(mesh.indices, np.int64).reshape(-1, 3)
    nodes, order = build_bvh(positions, triangles)
    return CollisionMesh(mesh.name, mesh.node, positions, triangles[order].astype(np.uint32),
                         nodes)


def prepare_collision_meshes(asset: Asset) -> list[CollisionMesh]:
    """The collision meshes in their contract dtypes (kinds and shapes checked)."""
    out = []
    for i, mesh in enumerate(base._list(getattr(asset, "collision_meshes", []),
                                        "collision_meshes")):
        where = f"collision_meshes[{i}]"
        if not isinstance(mesh, CollisionMesh):
            raise base.FieldError(where, f"expected a CollisionMesh, got {type(mesh).__name__}")
        bvh = np.asarray(mesh.bvh)
        if bvh.dtype != NODE or bvh.ndim != 1:
            raise base.FieldError(f"{where}.bvh", f"expected a 1-D array of bvh.NODE records, "
                                  f"got {bvh.dtype} {bvh.shape}")
        out.append(CollisionMesh(
            base._text(mesh.name, f"{where}.name"), base._int(mesh.node, f"{where}.node"),
            base._array(mesh.positions, f"{where}.positions", "f", np.float32, (3,)),
            base._array(mesh.triangles, f"{where}.triangles", "iu", np.uint32, (3,)),
            np.ascontiguousarray(bvh)))
    return out


def check_collision_meshes(asset: Asset, n_nodes: int) -> None:
    """Node indices, triangle indices, finite positions and a well-formed tree: one root,
    children after their parent (so a walk ends), leaves tiling the triangles once, boxes
    finite and ordered."""
    for i, mesh in enumerate(asset.collision_meshes):
        where = f"collision_meshes[{i}]"
        base._index(mesh.node, n_nodes, f"{where}.node")
        base.check_finite(mesh.positions, f"{where}.positions")
        base._indices(mesh.triangles.reshape(-1), len(mesh.positions), f"{where}.triangles",
                      "vertex indices")
        _check_tree(mesh.bvh, len(mesh.triangles), f"{where}.bvh")


def _check_tree(bvh: np.ndarray, triangles: int, field: str) -> None:
    n = len(bvh)
    if not n:
        raise base.FieldError(field, "expected at least the root node")
    first, count = bvh["first"].astype(np.int64), bvh["count"].astype(np.int64)
    if not triangles:
        if n != 1 or count[0] or first[0]:
            raise base.FieldError(field, "a mesh without triangles has one empty root node")
        return
    inner = np.flatnonzero(count == 0)
    bad = inner[(first[inner] <= inner) | (first[inner] + 1 >= n)]
    if len(bad):
        k = int(bad[0])
        raise base.FieldError(field, f"node {k}: children at {int(first[k])}, expected after "
                              f"the node and before {n - 1}")
    # node j is the left child of the nodes whose first is j, the right one of those whose
    # first is j - 1 (no first is 0 or n - 1: checked above)
    lefts = np.bincount(first[inner], minlength=n)
    if (lefts[1:] + lefts[:-1] != 1).any():
        raise base.FieldError(field, "expected every node but the root to be the child of "
                              "exactly one node")
    # leaf ranges tile 0..T-1 when one begins at 0 and every later start is another's end:
    # then each triangle is covered once (no histogram of an end beyond T: checked first)
    leaves = count > 0
    ends = first[leaves] + count[leaves]
    if ends.max() > triangles or count.sum() != triangles:
        raise base.FieldError(field, f"expected the leaves to hold triangles 0..{triangles - 1}"
                              " once each, in contiguous ranges")
    starts = np.bincount(first[leaves], minlength=triangles + 1)
    stops = np.bincount(ends, minlength=triangles + 1)
    if starts[0] != 1 or (starts[1:triangles] != stops[1:triangles]).any():
        raise base.FieldError(field, f"expected the leaves to hold triangles 0..{triangles - 1}"
                              " once each, in contiguous ranges")
    _check_boxes(bvh, field)


def _check_boxes(bvh: np.ndarray, field: str) -> None:
    """Boxes finite with ``low <= high``: one pass over each of the six columns as 1-D views
    (a ``(n, 3)`` field of the 32-byte records costs several times more); ``high - low`` is
    NaN or negative where a value is NaN or out of order, and infinite where one is. The
    message comes from the exact checks, which also accept the boxes whose difference only
    overflows."""
    columns = bvh.view(np.float32).reshape(len(bvh), NODE.itemsize // 4)
    for axis in range(3):
        with np.errstate(over="ignore", invalid="ignore"):
            size = columns[:, 3 + axis] - columns[:, axis]
        if np.count_nonzero(size >= 0) != len(size) or \
                np.count_nonzero(np.isfinite(size)) != len(size):
            break
    else:
        return
    low, high = bvh["low"], bvh["high"]
    base.check_finite(low, f"{field}.low")
    base.check_finite(high, f"{field}.high")
    if (low > high).any():
        k = int(np.flatnonzero((low > high).any(axis=1))[0])
        raise base.FieldError(field, f"node {k}: box low {low[k].tolist()} above high "
                              f"{high[k].tolist()}")
