"""A skin deformer and its clusters connected to the root as well as to their geometry and
bones, as ufbx's synthetic_bind_to_root has them: crafted FBX ASCII files, read by the adapter
and played back, against skinning written here in plain numpy from the bind pose. That file
also asks for dual-quaternion skinning, which sinewy does not do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fbx_ascii import HEADER
from fbx_playback import posed_corners, world_matrices
from sinewy.fbx.adapter import read_scene

#: A strip up the Y axis, two control points per row at y = 0..4 (mesh space).
ROWS = 5
POINTS = np.array([[x, float(y), 0.0] for y in range(ROWS) for x in (-0.5, 0.5)])
POLYGONS = [[2 * y, 2 * y + 1, 2 * y + 3, 2 * y + 2] for y in range(ROWS - 1)]
MESH_AT = np.array([0.0, 1.0, 0.0])
#: Bones: ``lower`` at the origin, ``upper`` its child 2 up, bent by BEND degrees about Z.
UPPER_AT = np.array([0.0, 2.0, 0.0])
BEND = 70.0
#: The weight of ``upper`` per row (``lower`` has the rest).
UPPER_WEIGHT = np.array([0.0, 0.1, 0.5, 0.9, 1.0])


def move(v) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = v
    return out


def about_z(degrees: float) -> np.ndarray:
    a = np.radians(degrees)
    out = np.eye(4)
    out[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return out


def fbx_matrix(m: np.ndarray) -> str:
    return ",".join(repr(float(v)) for v in m.T.ravel())  # column-major, as FBX stores them


def vec(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def skin_file(path: Path, skinning: str, to_root: bool) -> Path:
    """The strip bound with both bones straight (the bind pose), then ``upper`` bent."""
    mesh_bind = move(MESH_AT)
    links = {"lower": np.eye(4), "upper": move(UPPER_AT)}
    weights = {"lower": 1.0 - UPPER_WEIGHT, "upper": UPPER_WEIGHT}
    index = [i for p in POLYGONS for i in (*p[:-1], -p[-1] - 1)]
    objects = [
        f'\tGeometry: 100, "Geometry::", "Mesh" {{\n'
        f'\t\tVertices: *{POINTS.size} {{\n\t\t\ta: {vec(POINTS.ravel())}\n\t\t}}\n'
        f'\t\tPolygonVertexIndex: *{len(index)} {{\n\t\t\ta: {",".join(map(str, index))}\n'
        '\t\t}\n\t\tGeometryVersion: 124\n\t}\n',
        f'\tModel: 200, "Model::strip", "Mesh" {{\n\t\tVersion: 232\n\t\tProperties70:  {{\n'
        f'\t\t\tP: "Lcl Translation", "Lcl Translation", "", "A",{vec(MESH_AT)}\n\t\t}}\n\t}}\n',
        '\tModel: 300, "Model::lower", "LimbNode" {\n\t\tVersion: 232\n\t}\n',
        f'\tModel: 301, "Model::upper", "LimbNode" {{\n\t\tVersion: 232\n\t\tProperties70:  {{\n'
        f'\t\t\tP: "Lcl Translation", "Lcl Translation", "", "A",{vec(UPPER_AT)}\n'
        f'\t\t\tP: "Lcl Rotation", "Lcl Rotation", "", "A",0,0,{BEND!r}\n\t\t}}\n\t}}\n',
        f'\tDeformer: 400, "Deformer::", "Skin" {{\n\t\tVersion: 101\n'
        f'\t\tSkinningType: "{skinning}"\n\t}}\n',
    ]
    connections = ['\tC: "OO",200,0\n', '\tC: "OO",300,0\n', '\tC: "OO",301,300\n',
                   '\tC: "OO",100,200\n', '\tC: "OO",400,100\n']
    if to_root:  # what synthetic_bind_to_root adds (ufbx drops these with a warning)
        connections += ['\tC: "OO",400,0\n', '\tC: "OO",401,0\n', '\tC: "OO",402,0\n']
    for n, (bone, uid) in enumerate((("lower", 300), ("upper", 301))):
        w = np.repeat(weights[bone], 2)
        used = np.flatnonzero(w > 0)
        # As files store them: Transform is the mesh in the bone's space, both at bind time.
        to_bone = np.linalg.inv(links[bone]) @ mesh_bind
        objects.append(
            f'\tDeformer: {401 + n}, "SubDeformer::", "Cluster" {{\n\t\tVersion: 100\n'
            f'\t\tIndexes: *{len(used)} {{\n\t\t\ta: {",".join(map(str, used))}\n\t\t}}\n'
            f'\t\tWeights: *{len(used)} {{\n\t\t\ta: {vec(w[used])}\n\t\t}}\n'
            f'\t\tTransform: *16 {{\n\t\t\ta: {fbx_matrix(to_bone)}\n\t\t}}\n'
            f'\t\tTransformLink: *16 {{\n\t\t\ta: {fbx_matrix(links[bone])}\n\t\t}}\n\t}}\n')
        connections += [f'\tC: "OO",{401 + n},400\n', f'\tC: "OO",{uid},{401 + n}\n']
    path.write_text(f"{HEADER}Objects:  {{\n{''.join(objects)}}}\n"
                    f"Connections:  {{\n{''.join(connections)}}}\n")
    return path


def bone_matrices() -> np.ndarray:
    """Per bone, mesh space to world: bone world now @ inverse(bone world at bind) @ mesh world
    at bind."""
    worlds = [np.eye(4), move(UPPER_AT) @ about_z(BEND)]
    links = [np.eye(4), move(UPPER_AT)]
    return np.array([w @ np.linalg.inv(link) @ move(MESH_AT)
                     for w, link in zip(worlds, links, strict=True)])


def linear_blend() -> np.ndarray:
    m = bone_matrices()
    w = np.repeat(np.stack([1.0 - UPPER_WEIGHT, UPPER_WEIGHT], axis=1), 2, axis=0)
    p = np.c_[POINTS, np.ones(len(POINTS))]
    return np.einsum("vb,bij,vj->vi", w, m, p)[:, :3]


def dual_quaternion() -> np.ndarray:
    """Dual-quaternion skinning (Kavan et al.): blend the bones' unit dual quaternions,
    normalise, apply. Both bone matrices are rigid here."""
    def quat(r: np.ndarray) -> np.ndarray:  # (w, x, y, z) of a rotation about Z
        half = np.arctan2(r[1, 0], r[0, 0]) / 2
        return np.array([np.cos(half), 0.0, 0.0, np.sin(half)])

    def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        w1, v1, w2, v2 = a[0], a[1:], b[0], b[1:]
        return np.r_[w1 * w2 - v1 @ v2, w1 * v2 + w2 * v1 + np.cross(v1, v2)]

    duals = []
    for m in bone_matrices():
        real = quat(m[:3, :3])
        duals.append((real, 0.5 * mul(np.r_[0.0, m[:3, 3]], real)))
    out = []
    for point, upper in zip(POINTS, np.repeat(UPPER_WEIGHT, 2), strict=True):
        real = (1 - upper) * duals[0][0] + upper * duals[1][0]
        dual = (1 - upper) * duals[0][1] + upper * duals[1][1]
        norm = np.linalg.norm(real)
        real, dual = real / norm, dual / norm
        conj = real * [1, -1, -1, -1]
        rotated = mul(mul(real, np.r_[0.0, point]), conj)[1:]
        out.append(rotated + 2 * mul(dual, conj)[1:])
    return np.array(out)


def played_back(raw) -> np.ndarray:
    nodes = raw.nodes
    world = world_matrices(nodes.parents, nodes.translation, nodes.rotation, nodes.scale)
    to_source = np.linalg.inv(np.asarray(raw.metadata["source_to_engine"], np.float64))
    return posed_corners(raw, 0, world) @ to_source[:3, :3].T


def corners(points: np.ndarray) -> np.ndarray:
    return points[[i for polygon in POLYGONS for i in polygon]]


@pytest.mark.parametrize("to_root", [False, True], ids=["plain", "to_root"])
def test_skin_connected_to_the_root_still_deforms_its_mesh(tmp_path: Path, to_root: bool) -> None:
    raw = read_scene(skin_file(tmp_path / "skin.fbx", "Linear", to_root))
    assert len(raw.skins) == 1 and sorted(raw.nodes.names[b] for b in raw.skins[0].bones) == [
        "lower", "upper"]
    assert np.abs(played_back(raw) - corners(linear_blend())).max() < 1e-5
    dropped = [w for w in raw.warnings if "connected to root" in w]
    assert len(dropped) == (3 if to_root else 0), raw.warnings
    assert not any("skinning" in w for w in raw.warnings), raw.warnings


def test_dual_quaternion_skin_is_read_with_a_warning(tmp_path: Path) -> None:
    """The reference is not linear blending (a check of the test's own DQ code), and the
    converter says which skinning it uses instead."""
    raw = read_scene(skin_file(tmp_path / "dq.fbx", "DualQuaternion", to_root=True))
    assert np.abs(dual_quaternion() - linear_blend()).max() > 0.05
    assert any("dual-quaternion skinning" in w and "'strip'" in w for w in raw.warnings), \
        raw.warnings
    assert np.abs(played_back(raw) - corners(linear_blend())).max() < 1e-5


@pytest.mark.xfail(strict=True, reason="sinewy skins with linear blending only: no dual-"
                   "quaternion skinning (synthetic_bind_to_root's SkinningType DualQuaternion)")
def test_dual_quaternion_skin_matches_dual_quaternion_skinning(tmp_path: Path) -> None:
    raw = read_scene(skin_file(tmp_path / "dq.fbx", "DualQuaternion", to_root=True))
    assert np.abs(played_back(raw) - corners(dual_quaternion())).max() < 1e-4
