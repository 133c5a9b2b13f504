"""``sinewy anim`` / ``sinewy-anim``: pose a converted file on the CPU and write the skinned meshes
as OBJ.

``sinewy anim pose FILE.snw [--clip NAME|PART|INDEX] [--time T | --rest] [--source-space]
[--gpu] -o OUT.obj`` (``--gpu`` skins with the compute shaders, the CPU path's twin);
``sinewy anim view FILE`` is the character viewer (``sinewy.anim.viewer``).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
from sinewy.core.assets import Asset, AssetFormatError, Clip, load_asset
from sinewy.core.console import plugin_main
from sinewy.core.fileio import write_atomic
from sinewy.core.morph import rest_weights, sample_weights

from .animator import Animator
from .clips import AnimError, find_clip
from .pose import Skeleton
from .sampling import ClipSampler
from .skinning import mesh_positions

__all__ = ["AnimError", "add_commands", "find_clip", "main", "pose_asset", "to_source_space"]


def pose_asset(asset: Asset, clip: Clip | None, time: float, *, gpu: bool = False
               ) -> list[np.ndarray]:
    """Model-space positions of every mesh with ``clip`` at ``time`` s (rest pose when None):
    the clip's transforms and blend weights sampled, blend shapes, then skinning, with numpy,
    or on the GPU (compute shaders, read back) with ``gpu``."""
    if gpu:
        try:
            from .gpu import skin_once
        except ImportError as error:
            raise AnimError(f"--gpu skins through sinewy-render ({error}): pip install "
                            "'sinewy-anim[render]'") from None
        animator = Animator.for_asset(asset, clip, time=time, loop=False)
        return [positions for positions, _ in skin_once(asset, animator)]
    skeleton = Skeleton(asset.nodes)
    pose = skeleton.rest_pose()
    weights = rest_weights(asset)
    if clip is not None:
        ClipSampler(clip, len(skeleton)).sample(time, pose)
        sample_weights(clip, time, weights)
    return mesh_positions(asset, skeleton.pose_world(pose), weights)


def _source_to_engine(asset: Asset) -> np.ndarray:
    matrix = np.asarray(asset.metadata.get("source_to_engine", np.eye(4)), dtype=np.float64)
    return matrix.reshape(4, 4)


def to_source_space(asset: Asset, positions: list[np.ndarray]) -> list[np.ndarray]:
    """Positions back in the source file's units and axes (inverse of ``source_to_engine``)."""
    back = np.linalg.inv(_source_to_engine(asset))
    return [(p.astype(np.float64) @ back[:3, :3].T + back[:3, 3]) for p in positions]


def source_mirrored(asset: Asset) -> bool:
    """Whether the source's axes mirror the engine's (the converter then reversed the
    triangles, so the source-space output must reverse them back)."""
    return bool(np.linalg.det(_source_to_engine(asset)[:3, :3]) < 0)


def write_obj(path: Path, asset: Asset, positions: list[np.ndarray], *,
              reverse_winding: bool = False) -> None:
    """An OBJ with one group per mesh node (vertices then triangles), written atomically;
    ``reverse_winding`` writes every triangle in the opposite order. Names from the file are
    written by ``obj_name``, so none can start a line or split a group name."""
    by_node: dict[int, list[int]] = {}
    for index, mesh in enumerate(asset.meshes):
        by_node.setdefault(mesh.node, []).append(index)
    lines = [f"# sinewy-anim: {obj_name(str(asset.metadata.get('source', '')))}"]
    base = 1
    for node, meshes in by_node.items():
        lines.append(f"g {obj_name(asset.nodes.names[node])}")
        for index in meshes:
            lines.extend(f"v {x:.7g} {y:.7g} {z:.7g}" for x, y, z in positions[index])
            triangles = np.asarray(asset.meshes[index].indices, dtype=np.int64).reshape(-1, 3)
            if reverse_winding:
                triangles = triangles[:, ::-1]
            lines.extend(f"f {a} {b} {c}" for a, b, c in triangles + base)
            base += len(positions[index])
    write_atomic(path, "\n".join(lines) + "\n")


def obj_name(name: str) -> str:
    """``name`` as one OBJ token: percent-escaped (UTF-8, as in URLs, so ``unquote`` decodes
    it) where a character is whitespace or a line break, not printable, or one of ``#`` (a
    comment), ``\\`` (a line continuation) and ``%`` itself; other characters as they are."""
    if name.isprintable() and not _OBJ_UNSAFE.search(name):
        return name
    return "".join(c if c.isprintable() and not _OBJ_UNSAFE.match(c) else
                   "".join(f"%{byte:02X}" for byte in c.encode("utf-8", "surrogatepass"))
                   for c in name)


_OBJ_UNSAFE = re.compile(r"[\s#\\%]")


def _pose_command(options: argparse.Namespace) -> int:
    if options.rest:
        for flag, value in (("--time", options.time), ("--clip", options.clip)):
            if value is not None:
                raise AnimError(f"--rest poses the un-animated scene: it takes no {flag}")
    output = Path(options.output)
    _check_output(output)
    asset = load_asset(options.file)
    if not asset.meshes:
        raise AnimError(f"{options.file}: the file has no meshes to write")
    if not options.rest and not asset.clips:
        raise AnimError(f"{options.file}: the file has no clips (use --rest for the un-animated "
                        "scene)")
    clip = None if options.rest else find_clip(asset, options.clip, source=str(options.file))
    time = 0.0 if options.time is None else options.time
    # Outside the clip the pose would silently hold its first or last key (a frame number
    # given as seconds, say): refuse it, allowing half a sample past the end (a rounded
    # duration typed back). ``not <=`` also refuses NaN.
    if clip is not None and not 0.0 <= time <= clip.duration + 0.5 / clip.sample_rate:
        raise AnimError(f"--time {time:g}: expected seconds within clip {clip.name!r} "
                        f"(0..{clip.duration:g})")
    positions = pose_asset(asset, clip, time, gpu=options.gpu)
    if options.source_space:
        positions = to_source_space(asset, positions)
    try:
        write_obj(output, asset, positions,
                  reverse_winding=options.source_space and source_mirrored(asset))
    except OSError as error:
        raise AnimError(f"cannot write {output}: {error.strerror or error}") from None
    return 0


def _check_output(output: Path) -> None:
    """Refuse an output the OBJ cannot be written to, naming it (before any work)."""
    if output.is_dir():
        raise AnimError(f"cannot write {output}: it is a folder, expected an OBJ file path")
    folder = output.parent
    if not folder.is_dir():
        what = "is not a folder" if folder.exists() else "does not exist"
        raise AnimError(f"cannot write {output}: the folder {folder} {what}")


DESCRIPTION = ("pose a converted file and write the skinned meshes as OBJ; view a character "
               "(clips, crossfades, a crowd)")


def add_commands(commands: argparse._SubParsersAction) -> None:
    """Add ``pose`` and ``view`` to an argparse sub-parser set (``sinewy anim`` and
    ``sinewy-anim``)."""
    from .viewer import add_view_command

    add_view_command(commands)
    pose = commands.add_parser("pose", help="write the skinned meshes at a time as an OBJ")
    pose.add_argument("file", type=Path, help="a converted .snw file")
    pose.add_argument("--clip", help="clip name, a unique part of it, or its index "
                                     "(default: the first clip)")
    pose.add_argument("--time", type=float,
                      help="seconds from the start of the clip's FBX stack, 0..its duration "
                           "(default 0)")
    pose.add_argument("--rest", action="store_true", help="pose the un-animated scene instead")
    pose.add_argument("--source-space", action="store_true",
                      help="write in the source file's units and axes")
    pose.add_argument("--gpu", action="store_true",
                      help="skin with the compute shaders (needs sinewy-render and EGL)")
    pose.add_argument("-o", "--output", required=True, type=Path, help="the OBJ to write")
    pose.set_defaults(func=_guarded)


def _guarded(options: argparse.Namespace) -> int:
    """Run the pose command; bad input is one line on stderr and exit status 2."""
    try:
        return _pose_command(options)
    except (AnimError, AssetFormatError) as error:
        print(f"sinewy-anim: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise  # console_main ends quietly
    except OSError as error:
        print(f"sinewy-anim: {error.filename or ''}: {error.strerror or error}", file=sys.stderr)
        return 2


main = plugin_main("sinewy-anim", DESCRIPTION, add_commands)
"""Entry point of ``sinewy-anim`` (the commands of ``sinewy anim``); returns the exit status
(2 with a message on bad input)."""


if __name__ == "__main__":
    sys.exit(main())
