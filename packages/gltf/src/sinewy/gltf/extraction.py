"""A glTF 2.0 file read into the offline pipeline's ``RawScene`` (engine space: glTF is already
metres, +Y up, right-handed, xyzw quaternions, so no axis or unit change is applied).

The nodes of the chosen scene are put in depth order; each node with a mesh becomes one engine
mesh (a mesh used by several nodes is one mesh per node); a skinned mesh ignores its node's
transform (the spec): its vertices are placed by the joints alone.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from sinewy.core.assets import Mesh, Nodes
from sinewy.core.math import trs_decompose
from sinewy.offline.scene import RawScene, RawSkin

from . import draco
from .animation import read_clips
from .document import Document
from .errors import GltfError
from .materials import MaterialTable
from .meshes import read_mesh
from .tangents import generate_tangents

#: Extensions read; ``extensionsRequired`` naming any other refuses the file.
SUPPORTED = ("KHR_mesh_quantization", "KHR_texture_transform",
             "KHR_materials_emissive_strength")
#: What would read the extensions the converter lacks (named in the refusal).
READERS = {"KHR_draco_mesh_compression": f"DracoPy: {draco.EXTRA}",
           "EXT_meshopt_compression": "a meshopt decoder (meshoptimizer; not in sinewy-gltf "
                                      "yet)",
           "KHR_texture_basisu": "a KTX2/Basis Universal transcoder (not in sinewy-gltf)",
           "EXT_texture_webp": "a WebP image path (not in sinewy-gltf)"}
SKIPPED = {"KHR_lights_punctual": "lights", "KHR_materials_variants": "material variants"}
GLTF_SUFFIXES = (".glb", ".gltf")


def check_source(path: str | os.PathLike[str]) -> Path:
    """``path`` when it is a regular file; else a ``GltfError`` saying what it is."""
    file = Path(path)
    if file.is_dir():
        raise GltfError(f"{file}: is a folder, expected a .glb or .gltf file")
    if not file.is_file():
        what = "is not a regular file" if file.exists() else "no such file"
        raise GltfError(f"{file}: {what}, expected a .glb or .gltf file")
    return file


def _extensions(doc: Document, warnings: list[str]) -> None:
    for key in ("extensionsRequired", "extensionsUsed"):
        names = doc.json.get(key, [])
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise doc.fail(key, "expected an array of names")
    for name in doc.json.get("extensionsRequired", []):
        if name == draco.EXTENSION and draco.available():
            continue
        if name not in SUPPORTED:
            reader = READERS.get(name, "a reader sinewy-gltf does not have")
            raise doc.fail("extensionsRequired", f"{name} is needed to read this file: it "
                                                 f"takes {reader}")
    for name in doc.json.get("extensionsUsed", []):
        if name not in SUPPORTED and name != draco.EXTENSION:
            warnings.append(f"extension {name} ({SKIPPED.get(name, 'optional')}) is not read")
    for key, what in (("cameras", "cameras"),):
        if doc.items(key):
            warnings.append(f"{len(doc.items(key))} {what} skipped (not part of an asset)")


def _scene_order(doc: Document, scene: int | None) -> tuple[list[int], list[int]]:
    """The glTF nodes of the scene in depth order (breadth first) and each one's depth-order
    parent row (-1 for roots); a node with two parents or in a cycle is refused."""
    scenes = doc.items("scenes")
    if scene is None:
        scene = doc.json.get("scene", 0) if scenes else None
    if scene is None:  # no scene: every node that is nobody's child is a root
        children = {c for n in doc.items("nodes") if isinstance(n, dict)
                    for c in n.get("children", []) if isinstance(c, int)}
        roots = [i for i in range(len(doc.items("nodes"))) if i not in children]
    else:
        roots = doc.item("scenes", scene, "scene").get("nodes", [])
        if not isinstance(roots, list):
            raise doc.fail(f"scenes[{scene}].nodes", "expected an array")
    order: list[int] = []
    parents: list[int] = []
    seen: set[int] = set()
    level = [(root, -1, f"scenes[{scene}].nodes") for root in roots]
    while level:
        following = []
        for node, parent, field in level:
            doc.item("nodes", node, field)
            if node in seen:
                raise doc.fail(field, f"node {node} appears twice in the scene's hierarchy "
                                      "(two parents or a cycle), expected a tree")
            seen.add(node)
            row = len(order)
            order.append(node)
            parents.append(parent)
            children = doc.json["nodes"][node].get("children", [])
            if not isinstance(children, list):
                raise doc.fail(f"nodes[{node}].children", "expected an array")
            following += [(c, row, f"nodes[{node}].children") for c in children]
        level = following
    return order, parents


def _local(doc: Document, node: dict[str, Any], where: str) -> np.ndarray:
    """The node's local TRS as 10 float64 (t, r xyzw, s)."""
    if "matrix" in node:
        values = doc.vector(node["matrix"], 16, f"{where}.matrix")
        t, r, s = trs_decompose(values.reshape(4, 4).T)
        return np.concatenate([t, r, s])
    t = doc.vector(node.get("translation", [0.0, 0.0, 0.0]), 3, f"{where}.translation")
    r = doc.vector(node.get("rotation", [0.0, 0.0, 0.0, 1.0]), 4, f"{where}.rotation")
    s = doc.vector(node.get("scale", [1.0, 1.0, 1.0]), 3, f"{where}.scale")
    length = np.linalg.norm(r)
    if length < 1e-6:
        raise doc.fail(f"{where}.rotation", "a zero quaternion, expected a unit one")
    return np.concatenate([t, r / length, s])


def _nodes(doc: Document, order: list[int], parents: list[int], bones: set[int]) -> Nodes:
    trs = np.array([_local(doc, doc.json["nodes"][n], f"nodes[{n}]") for n in order]
                   ).reshape(-1, 10)
    depth = np.zeros(len(order), np.int64)
    for row, parent in enumerate(parents):
        depth[row] = depth[parent] + 1 if parent >= 0 else 0
    starts = np.flatnonzero(np.diff(depth, prepend=-1))
    ends = np.append(starts[1:], len(order)) if len(order) else starts
    names = [str(doc.json["nodes"][n].get("name") or f"node{n}") for n in order]
    return Nodes(names=names, parents=np.array(parents, np.int32),
                 levels=np.stack([starts, ends], axis=1).astype(np.int32).reshape(-1, 2),
                 translation=trs[:, :3].astype(np.float32), rotation=trs[:, 3:7].astype(
                     np.float32), scale=trs[:, 7:].astype(np.float32),
                 is_bone=np.array([n in bones for n in order], bool))


def _skin(doc: Document, index: int, rows: dict[int, int], joints: np.ndarray,
          weights: np.ndarray, mesh: int) -> RawSkin:
    skin = doc.item("skins", index, "node.skin")
    where = f"skins[{index}]"
    joint_nodes = skin.get("joints")
    if not isinstance(joint_nodes, list) or not joint_nodes:
        raise doc.fail(f"{where}.joints", "expected a non-empty array of nodes")
    for j, node in enumerate(joint_nodes):
        if not isinstance(node, int) or node not in rows:
            raise doc.fail(f"{where}.joints[{j}]", f"{node!r}: expected a node of the scene")
    count = len(joint_nodes)
    if "inverseBindMatrices" in skin:
        inverse_bind = doc.accessor(skin["inverseBindMatrices"], f"{where}.inverseBindMatrices")
        if inverse_bind.shape != (count, 4, 4):
            raise doc.fail(f"{where}.inverseBindMatrices", f"{inverse_bind.shape[:1]} MAT4, "
                                                           f"expected {count}")
    else:
        inverse_bind = np.tile(np.eye(4, dtype=np.float32), (count, 1, 1))
    if joints.max(initial=0) >= count:
        raise doc.fail(f"{where}.joints", f"a vertex names joint {int(joints.max())}, the skin "
                                          f"has {count}")
    weights = np.where(weights > 0, weights, 0.0)
    order = np.argsort(-weights, axis=1, kind="stable")
    weights = np.take_along_axis(weights, order, axis=1)
    joints = np.take_along_axis(joints, order, axis=1)
    totals = weights.sum(axis=1, keepdims=True)
    weights = np.where(totals > 0, weights / np.where(totals > 0, totals, 1.0), 0.0)
    weights[totals[:, 0] <= 0, 0] = 1.0  # no weight at all: on the first joint, as three.js
    return RawSkin(mesh=mesh, joints=np.where(weights > 0, joints, 0).astype(np.int32),
                   weights=weights.astype(np.float32),
                   bones=np.array([rows[n] for n in joint_nodes], np.int32),
                   inverse_bind=inverse_bind.astype(np.float32))


def read_scene(path: str | os.PathLike[str], *, scene: int | None = None) -> RawScene:
    """Read one glTF/GLB file into a ``RawScene``; ``GltfError`` names file and field (and a
    value of a JSON type no check foresaw is still one line naming the file)."""
    path = check_source(path)
    try:
        return _read_scene(Document.read(path), scene)
    except (TypeError, ValueError, KeyError, IndexError, AttributeError, OverflowError) as error:
        raise GltfError(f"{path}: malformed glTF ({type(error).__name__}: {error}), expected "
                        "the types the glTF 2.0 schema gives") from None


def _read_scene(doc: Document, scene: int | None) -> RawScene:
    warnings: list[str] = []
    _extensions(doc, warnings)
    order, parents = _scene_order(doc, scene)
    rows = {node: row for row, node in enumerate(order)}
    bones = {j for s in doc.items("skins") if isinstance(s, dict)
             for j in s.get("joints", []) if isinstance(j, int)}
    nodes = _nodes(doc, order, parents, bones)
    table = MaterialTable(doc, warnings)
    meshes: list[Mesh] = []
    skins: list[RawSkin] = []
    stats, channels, rest = [], {}, []
    for row, node_index in enumerate(order):
        node = doc.json["nodes"][node_index]
        if "mesh" not in node:
            continue
        parts = read_mesh(doc, node["mesh"], row, nodes.names[row], warnings)
        if parts is None:
            continue
        mesh = parts.mesh
        mesh.material_ids = table.slots(parts.materials)
        if mesh.tangents is None and any(table.materials[m].normal_texture >= 0
                                         for m in mesh.material_ids if m >= 0):
            mesh.tangents = generate_tangents(mesh.positions, mesh.normals, mesh.uvs,
                                              mesh.indices)
        targets = mesh.morph_targets
        if targets is not None:
            if "weights" in node:
                targets.channel_weights = doc.vector(
                    node["weights"], targets.channel_count, f"nodes[{node_index}].weights"
                ).astype(np.float32)
            channels[node_index] = (len(rest), targets.channel_count)
            rest.extend(targets.channel_weights.tolist())
        if "skin" in node and parts.joints is not None:
            skins.append(_skin(doc, node["skin"], rows, parts.joints, parts.weights,
                               len(meshes)))
        elif "skin" in node:
            warnings.append(f"nodes[{node_index}]: a skin but no JOINTS_0, drawn unskinned")
        meshes.append(mesh)
        stats.append(parts.stats)
    clips = read_clips(doc, rows, nodes, channels, np.array(rest, np.float32), warnings)
    metadata = {
        "gltf_generator": str(doc.json["asset"].get("generator", "")),
        "source_axes": ["+X", "+Y", "+Z"],
        "source_unit_metres": 1.0,
        "source_to_engine": np.eye(4).tolist(),
        "gltf_nodes": order,
        "mesh_stats": stats,
        "skin_clusters": len(skins),
    }
    return RawScene(nodes=nodes, meshes=meshes, skins=skins, clips=clips, metadata=metadata,
                    warnings=warnings, materials=table.materials, images=table.images)
