"""``sinewy fbx`` / ``sinewy-fbx``: ``convert IN... -o OUT`` and ``info FILE.fbx``. Errors are one
line each."""

from __future__ import annotations

import argparse
import functools
import json
import sys
from typing import Any

from sinewy.core.console import plugin_main
from sinewy.offline.cli import add_batch_options, add_pipeline_options, guarded, run_batch

# The converter (numpy, ufbx's reader, the reduction) is imported by the commands that run it,
# not to build the parser: ``sinewy-fbx --help`` starts in a fraction of the time.


def add_commands(commands: Any) -> None:
    """Add ``convert`` and ``info`` to an argparse sub-parser set."""
    convert = commands.add_parser("convert", help="convert FBX files or folders to .snw")
    convert.add_argument("inputs", nargs="+", metavar="IN", help="FBX files or folders")
    convert.add_argument("-o", "--output", required=True, metavar="OUT",
                         help="output .snw (one input file) or folder (mirrors input names)")
    add_pipeline_options(convert)
    convert.add_argument("--texture-dir", metavar="DIR",
                         help="also look for texture files here (else only inside each FBX's "
                              "folder)")
    add_batch_options(convert)
    convert.set_defaults(func=functools.partial(guarded, _convert))
    info = commands.add_parser("info", help="describe an FBX file")
    info.add_argument("file", metavar="FILE.fbx")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(func=functools.partial(guarded, _info))


def _convert(options: argparse.Namespace) -> int:
    from .convert import FRONTEND

    return run_batch(options, frontends=[FRONTEND],
                     **({"texture_dir": options.texture_dir} if options.texture_dir else {}))


def _info(options: argparse.Namespace) -> int:
    from .adapter import read_info

    info = read_info(options.file)
    print(json.dumps(info, indent=2) if options.json else format_info(options.file, info))
    return 0


def format_info(path: str, info: dict[str, Any]) -> str:
    """A description of an FBX file from ``adapter.read_info``."""
    lines = [f"{path}: FBX {info['version']} {info['format']}, {info['creator'] or 'unknown'}",
             f"  unit {info['unit_metres']:g} m, {info['fps']:g} fps, {info['nodes']} nodes, "
             f"{info['bones']} bones, {info['skin_clusters']} skin clusters"]
    for mesh in info["meshes"]:
        lines.append(f"  mesh {mesh['name']!r}: {mesh['control_points']} control points, "
                     f"{mesh['corners']} corners, {mesh['faces']} faces, {mesh['triangles']} "
                     f"triangles, {mesh['skin_clusters']} clusters, {mesh['blend_channels']} "
                     "blend channels")
    for stack in info["stacks"]:
        lines.append(f"  stack {stack['name']!r}: {stack['start']:g}..{stack['end']:g} s, "
                     f"{stack['keys']} keys")
    return "\n".join(lines)


DESCRIPTION = "convert FBX files to .snw, describe FBX files"

main = plugin_main("sinewy-fbx", DESCRIPTION, add_commands)
"""Entry point of the ``sinewy-fbx`` console script (the commands of ``sinewy fbx``)."""


if __name__ == "__main__":
    sys.exit(main())
