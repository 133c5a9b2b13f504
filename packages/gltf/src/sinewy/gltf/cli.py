"""``sinewy gltf`` / ``sinewy-gltf``: ``convert IN... -o OUT`` and ``info FILE``. Errors are one
line each."""

from __future__ import annotations

import argparse
import functools
import json
import sys
from typing import Any

from sinewy.core.console import plugin_main
from sinewy.fbx.errors import FbxError
from sinewy.fbx.report import format_report

from .convert import convert_file
from .extraction import read_scene


def add_commands(commands: Any) -> None:
    """Add ``convert`` and ``info`` to an argparse sub-parser set."""
    convert = commands.add_parser("convert", help="convert a .glb/.gltf file to .snw")
    convert.add_argument("input", metavar="IN", help="a .glb or .gltf file")
    convert.add_argument("-o", "--output", required=True, metavar="OUT", help="output .snw")
    convert.add_argument("--max-error", type=float, default=0.1, metavar="MM",
                         help="largest animation error in mm (0: keep every key; default 0.1)")
    convert.add_argument("--influences", type=int, default=4, metavar="N",
                         help="skin influences kept per vertex (1..8, default 4)")
    convert.add_argument("--no-quantise", action="store_true", help="store keys as float32")
    convert.add_argument("--corner-map", action="store_true",
                         help="also store each mesh's source-corner map")
    convert.add_argument("--scene", type=int, metavar="N",
                         help="the scene to convert (default: the file's default scene)")
    convert.add_argument("--report", action="store_true",
                         help="print each step and its measured effect")
    convert.set_defaults(func=functools.partial(_guarded, _convert))
    info = commands.add_parser("info", help="describe a .glb/.gltf file")
    info.add_argument("file", metavar="FILE")
    info.set_defaults(func=functools.partial(_guarded, _info))


def _convert(options: argparse.Namespace) -> int:
    report = convert_file(options.input, options.output, max_error_mm=options.max_error,
                          influences=options.influences, quantise=not options.no_quantise,
                          corner_map=options.corner_map, detailed=options.report,
                          scene=options.scene)
    if options.report:
        print(format_report(report))
    return 0


def _info(options: argparse.Namespace) -> int:
    raw = read_scene(options.file)
    print(json.dumps({
        "nodes": len(raw.nodes), "bones": int(raw.nodes.is_bone.sum()),
        "meshes": [{"name": m.name, "vertices": m.vertex_count, "triangles": m.triangle_count,
                    "submeshes": len(m.submeshes),
                    "morph_targets": m.morph_targets.channel_count if m.morph_targets else 0}
                   for m in raw.meshes],
        "skins": len(raw.skins), "materials": len(raw.materials), "images": len(raw.images),
        "clips": [{"name": c.name, "duration": c.duration, "sample_rate": c.sample_rate}
                  for c in raw.clips],
        "warnings": raw.warnings}, indent=2))
    return 0


def _guarded(command: Any, options: argparse.Namespace) -> int:
    """Run a command; every failure is one line on stderr and a non-zero exit status."""
    try:
        return command(options)
    except FbxError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


DESCRIPTION = "convert glTF 2.0 (.glb/.gltf) files to .snw, describe them"

main = plugin_main("sinewy-gltf", DESCRIPTION, add_commands)
"""Entry point of the ``sinewy-gltf`` console script (the commands of ``sinewy gltf``)."""


if __name__ == "__main__":
    sys.exit(main())
