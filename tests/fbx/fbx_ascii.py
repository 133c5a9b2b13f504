"""Minimal ASCII FBX 7.5 files written from scratch, for cases no shared file covers (a polygon
with tens of thousands of corners, a stack with no nodes to animate). ufbx reads them."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

#: The header and global settings (Y up, 1 unit = 1 m, 24 fps), before ``Objects``.
HEADER = """; FBX 7.5.0 project file
FBXHeaderExtension:  {
\tFBXHeaderVersion: 1003
\tFBXVersion: 7500
}
GlobalSettings:  {
\tVersion: 1000
\tProperties70:  {
\t\tP: "UpAxis", "int", "Integer", "",1
\t\tP: "UpAxisSign", "int", "Integer", "",1
\t\tP: "FrontAxis", "int", "Integer", "",2
\t\tP: "FrontAxisSign", "int", "Integer", "",1
\t\tP: "CoordAxis", "int", "Integer", "",0
\t\tP: "CoordAxisSign", "int", "Integer", "",1
\t\tP: "UnitScaleFactor", "double", "Number", "",100
\t\tP: "TimeMode", "enum", "", "",11
\t}
}
"""
#: FBX time units per second.
KTIME = 46186158000


def write_fbx(path: Path, *, corners: Sequence[tuple[float, float, float]] | None = None,
              polygons: Sequence[Sequence[int]] = (), stack_seconds: float | None = None,
              model: bool = True, name: str = "shape") -> Path:
    """An FBX file with one mesh node ``name`` (``corners``, ``polygons`` as corner indices)
    unless ``model`` is false, and one animation stack of ``stack_seconds`` with no curves."""
    objects, links = [], []
    if model:
        objects.append(f'\tModel: 100, "Model::{name}", "Mesh" {{\n\t\tVersion: 232\n\t}}\n')
        links.append('\tC: "OO",100,0\n')
    if model and corners is not None:
        index = [i for polygon in polygons for i in (*polygon[:-1], -polygon[-1] - 1)]
        values = ",".join(repr(float(v)) for corner in corners for v in corner)
        objects.append(
            f'\tGeometry: 200, "Geometry::", "Mesh" {{\n'
            f'\t\tVertices: *{3 * len(corners)} {{\n\t\t\ta: {values}\n\t\t}}\n'
            f'\t\tPolygonVertexIndex: *{len(index)} {{\n\t\t\ta: {",".join(map(str, index))}\n'
            '\t\t}\n\t\tGeometryVersion: 124\n\t}\n')
        links.append('\tC: "OO",200,100\n')
    if stack_seconds is not None:
        objects.append(
            '\tAnimationStack: 300, "AnimStack::Take 001", "" {\n\t\tProperties70:  {\n'
            f'\t\t\tP: "LocalStart", "KTime", "Time", "",0\n'
            f'\t\t\tP: "LocalStop", "KTime", "Time", "",{round(stack_seconds * KTIME)}\n'
            '\t\t}\n\t}\n\tAnimationLayer: 301, "AnimLayer::BaseLayer", "" {\n\t}\n')
        links.append('\tC: "OO",301,300\n')
    path.write_text(f"{HEADER}Objects:  {{\n{''.join(objects)}}}\n"
                    f"Connections:  {{\n{''.join(links)}}}\n")
    return path
