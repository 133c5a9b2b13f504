"""Rotation space (RotationOrder, PreRotation, PostRotation) and the flags that turn it off
(RotationActive off, RotationSpaceForLimitOnly on), as ufbx's casegen_rotation_space and
casegen_rotation_order scenes set them: crafted FBX ASCII files, read by the adapter and played
back, against the FBX SDK's transform chain written here in plain numpy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fbx_ascii import HEADER, KTIME
from fbx_playback import posed_corners, world_matrices
from sinewy.fbx.adapter import read_scene

#: A small asymmetric shape: a quad and a triangle (polygon corner indices).
POINTS = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0],
                   [1.0, 1.0, 1.0]])
POLYGONS = [[0, 1, 4, 2], [0, 3, 1]]
ORDERS = ["XYZ", "XZY", "YZX", "YXZ", "ZXY", "ZYX"]  # FBX's RotationOrder enum


def euler(degrees, order: str = "XYZ") -> np.ndarray:
    """4x4 rotation applying the axes in ``order`` (``"XYZ"``: X first, ``Rz @ Ry @ Rx``)."""
    out = np.eye(4)
    for axis in order:
        i = "XYZ".index(axis)
        a = np.radians(degrees[i])
        c, s = np.cos(a), np.sin(a)
        j, k = [n for n in range(3) if n != i]
        m = np.eye(4)
        m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
        if i == 1:  # about Y the sine signs are the other way round
            m[j, k], m[k, j] = s, -s
        out = m @ out
    return out


def move(v) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = v
    return out


def local(case: dict) -> np.ndarray:
    """The FBX SDK's node transform: T Roff Rp Rpre R Rpost^-1 Rp^-1 Soff Sp S Sp^-1, where the
    rotation space (Rpre, Rpost, the order) counts only with RotationActive on and
    RotationSpaceForLimitOnly off."""
    on = case["active"] and not case["limit_only"]
    order = ORDERS[case["order"]] if on else "XYZ"
    pre = euler(case["pre"]) if on else np.eye(4)
    post = euler(case["post"]).T if on else np.eye(4)
    rp, sp = np.asarray(case["rp"], float), np.asarray(case["sp"], float)
    return (move(case["t"]) @ move(case["roff"]) @ move(rp) @ pre
            @ euler(case["r"], order) @ post @ move(-rp) @ move(case["soff"]) @ move(sp)
            @ np.diag([*case["s"], 1.0]) @ move(-sp))


def vec(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def model(uid: int, name: str, case: dict, animated: bool = False) -> str:
    props = {"Lcl Translation": case["t"], "Lcl Rotation": case["r"], "Lcl Scaling": case["s"],
             "PreRotation": case["pre"], "PostRotation": case["post"],
             "RotationPivot": case["rp"], "RotationOffset": case["roff"],
             "ScalingPivot": case["sp"], "ScalingOffset": case["soff"]}
    lines = [f'\t\t\tP: "RotationOrder", "enum", "", "",{case["order"]}',
             f'\t\t\tP: "RotationActive", "bool", "", "",{int(case["active"])}',
             f'\t\t\tP: "RotationSpaceForLimitOnly", "bool", "", "",{int(case["limit_only"])}']
    for key, value in props.items():
        kind = ('"Vector3D", "Vector", ""' if not key.startswith("Lcl")
                else f'"{key}", "", "A{"+" if animated and key == "Lcl Rotation" else ""}"')
        lines.append(f'\t\t\tP: "{key}", {kind},{vec(value)}')
    body = "\n".join(lines)
    return (f'\tModel: {uid}, "Model::{name}", "Mesh" {{\n\t\tVersion: 232\n'
            f'\t\tProperties70:  {{\n{body}\n\t\t}}\n\t}}\n')


def geometry(uid: int) -> str:
    index = [i for p in POLYGONS for i in (*p[:-1], -p[-1] - 1)]
    return (f'\tGeometry: {uid}, "Geometry::", "Mesh" {{\n'
            f'\t\tVertices: *{POINTS.size} {{\n\t\t\ta: {vec(POINTS.ravel())}\n\t\t}}\n'
            f'\t\tPolygonVertexIndex: *{len(index)} {{\n\t\t\ta: {",".join(map(str, index))}\n'
            '\t\t}\n\t\tGeometryVersion: 124\n\t}\n')


def case(order: int = 0, active: bool = True, limit_only: bool = False, **values) -> dict:
    out = {"order": order, "active": active, "limit_only": limit_only, "t": (0, 0, 0),
           "r": (0, 0, 0), "s": (1, 1, 1), "pre": (0, 0, 0), "post": (0, 0, 0),
           "rp": (0, 0, 0), "roff": (0, 0, 0), "sp": (0, 0, 0), "soff": (0, 0, 0)}
    return out | values


# Every combination of the flags over casegen_rotation_space's hardest parameters, plus pivots,
# offsets and a non-uniform scale (which the rotation space change must move around).
ROTATION = {"r": (30, 60, 90), "pre": (30, 60, 90), "post": (30, 60, 90)}
PIVOTED = {"r": (45, -45, 90), "pre": (0, 0, 90), "post": (-30, 0, 0), "rp": (1, 2, 3),
           "roff": (0.5, 0, -1), "sp": (-1, 0.5, 2), "soff": (0, 1, 0), "s": (2, 1, 0.5)}
CASES = [case(order, active, limit_only, t=(4 * i, 0, 4 * j), **params)
         for i, (order, active, limit_only) in enumerate(
             (o, a, lim) for o in (0, 1, 5) for a in (True, False) for lim in (False, True))
         for j, params in enumerate((ROTATION, PIVOTED, {"r": (90, 90, 90)}))]


def scene_file(path: Path, cases: list[dict], parent: dict | None = None) -> Path:
    """One mesh node per case (sharing one geometry), each under a ``parent`` node if given."""
    objects = [geometry(9000)]
    links = []
    if parent is not None:
        objects.append(model(8000, "parent", parent))
        links.append('\tC: "OO",8000,0\n')
    for n, c in enumerate(cases):
        objects.append(model(1000 + n, f"node{n}", c))
        links.append(f'\tC: "OO",{1000 + n},{8000 if parent is not None else 0}\n')
        links.append(f'\tC: "OO",9000,{1000 + n}\n')
    path.write_text(f"{HEADER}Objects:  {{\n{''.join(objects)}}}\n"
                    f"Connections:  {{\n{''.join(links)}}}\n")
    return path


def corners(world: np.ndarray) -> np.ndarray:
    p = np.c_[POINTS, np.ones(len(POINTS))] @ world.T
    return p[[i for polygon in POLYGONS for i in polygon], :3]


def played_back(raw, name: str, frame: int | None = None) -> np.ndarray:
    """World corners of the mesh of node ``name`` (source space), at rest or a clip frame."""
    nodes = raw.nodes
    if frame is None:
        world = world_matrices(nodes.parents, nodes.translation, nodes.rotation, nodes.scale)
    else:
        clip = raw.clips[0]
        world = world_matrices(nodes.parents, clip.translation[frame], clip.rotation[frame],
                               clip.scale[frame])
    index = next(i for i, m in enumerate(raw.meshes) if nodes.names[m.node] == name)
    to_source = np.linalg.inv(np.asarray(raw.metadata["source_to_engine"], np.float64))
    return posed_corners(raw, index, world) @ to_source[:3, :3].T


@pytest.mark.parametrize("under_parent", [False, True], ids=["root", "child"])
def test_rotation_space_counts_only_when_active(tmp_path: Path, under_parent: bool) -> None:
    parent = case(5, active=False, **PIVOTED) if under_parent else None
    raw = read_scene(scene_file(tmp_path / "space.fbx", CASES, parent))
    above = local(parent) if parent is not None else np.eye(4)
    for n, c in enumerate(CASES):
        expected = corners(above @ local(c))
        gap = np.abs(played_back(raw, f"node{n}") - expected).max()
        assert gap < 1e-4, (n, c, gap)


def test_rotation_order_without_rotation_active_is_xyz(tmp_path: Path) -> None:
    """casegen_rotation_order: each order, on and off, over its rotations."""
    rotations = [(45, 0, 0), (90, 45, 0), (0, 90, 45), (30, 60, 90), (45, -45, 90)]
    cases = [case(order, active, t=(4 * j, 0, 4 * order + 24 * active), r=r)
             for order in range(6) for active in (True, False) for j, r in enumerate(rotations)]
    raw = read_scene(scene_file(tmp_path / "order.fbx", cases))
    for n, c in enumerate(cases):
        assert np.abs(played_back(raw, f"node{n}") - corners(local(c))).max() < 1e-4, (n, c)


def animated_file(path: Path, c: dict, keys: list[tuple[int, tuple[float, float, float]]],
                  stop: int) -> Path:
    """Two mesh nodes of case ``c``: ``spinner``, whose Lcl Rotation has linear keys (frame,
    xyz) at 24 fps, and ``still``, not animated."""
    frame = KTIME // 24
    times = ",".join(str(f * frame) for f, _ in keys)
    objects = [geometry(9000), model(1000, "spinner", c, animated=True), model(1001, "still", c),
               '\tAnimationStack: 2000, "AnimStack::Take", "" {\n\t\tProperties70:  {\n'
               '\t\t\tP: "LocalStart", "KTime", "Time", "",0\n'
               f'\t\t\tP: "LocalStop", "KTime", "Time", "",{stop * frame}\n\t\t}}\n\t}}\n'
               '\tAnimationLayer: 2001, "AnimLayer::Base", "" {\n\t}\n'
               '\tAnimationCurveNode: 2002, "AnimCurveNode::R", "" {\n\t\tProperties70:  {\n'
               + "".join(f'\t\t\tP: "d|{a}", "Number", "", "A",0\n' for a in "XYZ")
               + '\t\t}\n\t}\n']
    links = ['\tC: "OO",1000,0\n', '\tC: "OO",9000,1000\n', '\tC: "OO",1001,0\n',
             '\tC: "OO",9000,1001\n', '\tC: "OO",2001,2000\n',
             '\tC: "OO",2002,2001\n', '\tC: "OP",2002,1000, "Lcl Rotation"\n']
    for axis in range(3):
        values = vec(v[axis] for _, v in keys)
        objects.append(
            f'\tAnimationCurve: {2003 + axis}, "AnimCurve::", "" {{\n\t\tDefault: 0\n'
            f'\t\tKeyVer: 4009\n\t\tKeyTime: *{len(keys)} {{\n\t\t\ta: {times}\n\t\t}}\n'
            f'\t\tKeyValueFloat: *{len(keys)} {{\n\t\t\ta: {values}\n\t\t}}\n'
            '\t\tKeyAttrFlags: *1 {\n\t\t\ta: 260\n\t\t}\n'
            '\t\tKeyAttrDataFloat: *4 {\n\t\t\ta: 0,0,0,0\n\t\t}\n'
            f'\t\tKeyAttrRefCount: *1 {{\n\t\t\ta: {len(keys)}\n\t\t}}\n\t}}\n')
        links.append(f'\tC: "OP",{2003 + axis},2002, "d|{"XYZ"[axis]}"\n')
    path.write_text(f"{HEADER}Objects:  {{\n{''.join(objects)}}}\n"
                    f"Connections:  {{\n{''.join(links)}}}\n")
    return path


@pytest.mark.parametrize("active", [True, False], ids=["active", "inactive"])
def test_animated_rotation_follows_the_rotation_space_rule(tmp_path: Path, active: bool) -> None:
    """Every frame of a clip that turns a node with ZYX order, pre/post-rotation and pivots:
    the Euler angles are interpolated per axis, then composed as the flags say."""
    keys = [(0, (0.0, 0.0, 0.0)), (12, (90.0, 30.0, 180.0)), (24, (10.0, -80.0, 250.0))]
    c = case(5, active=active, **(PIVOTED | {"r": keys[0][1]}))
    raw = read_scene(animated_file(tmp_path / "spin.fbx", c, keys, stop=24))
    assert len(raw.clips[0].rotation) == 25
    for frame in range(25):
        r = [np.interp(frame, [f for f, _ in keys], [v[a] for _, v in keys]) for a in range(3)]
        expected = corners(local(c | {"r": r}))
        gap = np.abs(played_back(raw, "spinner", frame) - expected).max()
        assert gap < 1e-4, (frame, gap)
        still = np.abs(played_back(raw, "still", frame) - corners(local(c))).max()
        assert still < 1e-4, (frame, still)
