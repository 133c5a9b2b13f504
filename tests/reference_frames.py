"""Reference frames exported by the authoring tools (``.obj`` beside the shared FBX files), and
the comparison of a played-back mesh against them (per polygon corner, in source space).

Naming (shared/assets/fbx/README.md): ``<scene>.obj`` is the un-animated scene,
``<scene>_<frame>.obj`` frame N of the default stack, ``<scene>_<stack>_<frame>.obj`` frame N of
the stack whose name contains ``<stack>``; ``<scene>`` is the FBX name without its
``_<version>_<ascii|binary>`` suffix. Directives in comments: ``# ufbx:tolerance=X``,
``# ufbx:bad_order`` (compare as nearest-point sets), ``# ufbx:position_scale=S``,
``# ufbx:transform_skin`` (the tool drew the skinned mesh at ``geometry_to_world @
inverse(bind pose of the mesh node) @ skinned``: ``transform_skin`` applies that to plain
linear blend skinning, for comparing a playback that does not).

A test helper (not part of any distribution): the fidelity tests of the converter and the
runtime, and the benchmarks, read the reference frames with it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from sinewy.core.assets import Asset

DEFAULT_TOLERANCE = 0.001
# Stacks that follow one another on one timeline: frame offsets of each stack (README).
_STACK_OFFSETS = {"maya_game_sausage": {"spin": 20, "deform": 40}}
_SCENE_SUFFIX = re.compile(r"_\d{4}_(ascii|binary)(_[a-z]+)?$")


@dataclass(frozen=True)
class ReferenceFrame:
    """One reference ``.obj``: the FBX it belongs to, the stack (``None``: the rest pose; ``""``:
    the default stack), the frame, and the time in seconds on the file's timeline."""

    fbx: Path
    obj: Path
    stack: str | None
    frame: int
    time: float

    @property
    def id(self) -> str:
        """``fbx-stem:obj-stem``, a test id."""
        return f"{self.fbx.stem}:{self.obj.stem}"


@dataclass
class ReferenceMesh:
    """An ``.obj``: per group name, the positions of every face corner in order; directives."""

    groups: dict[str, np.ndarray]
    directives: dict[str, str] = field(default_factory=dict)

    @property
    def tolerance(self) -> float:
        """The file's ``tolerance`` directive (source units), or the default."""
        return float(self.directives.get("tolerance", DEFAULT_TOLERANCE))

    @property
    def transform_skin(self) -> bool:
        """Whether the tool drew skinned meshes transformed by their node a second time."""
        return "transform_skin" in self.directives


def transform_skin(skinned: np.ndarray, geometry_to_world: np.ndarray,
                   bind_pose: np.ndarray) -> np.ndarray:
    """Plain linear blend skinning results ``(n, 3)`` as the tool of a ``transform_skin``
    reference drew them: ``geometry_to_world @ inverse(bind_pose) @ p`` (the mesh node's
    geometry-to-world matrix at that time, its world matrix in the bind pose)."""
    matrix = np.asarray(geometry_to_world, np.float64) @ np.linalg.inv(bind_pose)
    return np.asarray(skinned, np.float64) @ matrix[:3, :3].T + matrix[:3, 3]


def scene_name(fbx: Path) -> str:
    """The FBX file name without ``_<version>_<ascii|binary>[_suffix]``."""
    return _SCENE_SUFFIX.sub("", fbx.stem)


def reference_frames(folder: Path) -> list[ReferenceFrame]:
    """Every (FBX file, reference ``.obj``) pair under ``folder``, sorted."""
    fbx_files = sorted(folder.rglob("*.fbx"))
    scenes: dict[str, list[Path]] = {}
    for fbx in fbx_files:
        scenes.setdefault(scene_name(fbx), []).append(fbx)
    frames = []
    for obj in sorted(folder.rglob("*.obj")):
        matches = [s for s in scenes if obj.stem == s or obj.stem.startswith(s + "_")]
        if not matches:
            continue
        scene = max(matches, key=len)
        rest = obj.stem[len(scene):].lstrip("_")
        if not rest:
            stack, frame = None, 0
        else:
            *stack_parts, number = rest.split("_")
            if not number.isdigit():
                continue
            stack, frame = "_".join(stack_parts), int(number)
        fps = 30.0 if scene.startswith("max") else 24.0
        offset = _STACK_OFFSETS.get(scene, {}).get(stack or "", 0)
        for fbx in scenes[scene]:
            if fbx.parent == obj.parent:
                frames.append(ReferenceFrame(fbx, obj, stack, frame, (frame + offset) / fps))
    return frames


def read_obj(path: Path) -> ReferenceMesh:
    """Face-corner positions per group and the ``# ufbx:`` directives of an ``.obj``."""
    positions: list[list[float]] = []
    corners: dict[str, list[int]] = {}
    directives: dict[str, str] = {}
    group = "default"
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if line.startswith("# ufbx:"):
            key, _, value = line[len("# ufbx:"):].strip().partition("=")
            directives[key] = value
        elif line.startswith("v "):
            positions.append([float(x) for x in line.split()[1:4]])
        elif line.startswith(("g ", "o ")):
            group = line[2:].strip() or "default"
        elif line.startswith("f "):
            try:
                index = [int(c.split("/")[0]) for c in line.split()[1:]]
            except ValueError:
                raise ValueError(f"{path}:{number}: bad face line {line!r}") from None
            corners.setdefault(group, []).extend(i - 1 if i > 0 else len(positions) + i
                                                 for i in index)
    table = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    return ReferenceMesh({g: table[i] for g, i in corners.items()}, directives)


def _group_for(names: set[str], groups: dict[str, np.ndarray]) -> str | None:
    for key in groups:  # exact, then the last of Maya's group names, then Blender's Object_Mesh
        if key in names:
            return key
    for key in groups:
        if key.split()[-1] in names:
            return key
    for key in groups:
        if key.split("_")[0] in names:
            return key
    return None


def corner_errors(asset: Asset, positions: list[np.ndarray], reference: ReferenceMesh
                  ) -> dict[str, float]:
    """Per matched mesh, the largest distance between its polygon corners (``positions`` per
    mesh, in the reference's space) and the reference's, scaled by ``position_scale``."""
    scale = float(reference.directives.get("position_scale", 1.0))
    errors = {}
    for index, mesh in enumerate(asset.meshes):
        key = _group_for({mesh.name, asset.nodes.names[mesh.node]}, reference.groups)
        if key is None:
            continue
        if mesh.corner_vertices is None:
            raise ValueError(f"mesh {mesh.name!r} has no corner map (convert with "
                             "--corner-map / corner_map=True)")
        ours = np.asarray(positions[index], dtype=np.float64)[mesh.corner_vertices] * scale
        theirs = reference.groups[key] * scale
        if ours.shape != theirs.shape:
            raise ValueError(f"mesh {mesh.name!r}: {len(ours)} corners, the reference group "
                             f"{key!r} has {len(theirs)}")
        if "bad_order" in reference.directives:
            gap = np.sqrt(((ours[:, None] - theirs[None]) ** 2).sum(-1)).min(axis=1)
        else:
            gap = np.linalg.norm(ours - theirs, axis=1)
        errors[mesh.name] = float(gap.max(initial=0.0))
    return errors
