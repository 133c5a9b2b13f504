"""``sinewy gltf`` / ``sinewy-gltf``: ``convert IN... -o OUT`` and ``info FILE``. Errors are one
line each."""

from __future__ import annotations

import argparse
import functools
import json
import sys
from typing import Any

from sinewy.core.console import plugin_main
from sinewy.offline.cli import add_pipeline_options, guarded, pipeline_settings
from sinewy.offline.report import format_report

from .convert import convert_file
from .extraction import read_scene


def add_commands(commands: Any) -> None:
    """Add ``convert`` and ``info`` to an argparse sub-parser set."""
    convert = commands.add_parser("convert", help="convert a .glb/.gltf file to .snw")
    convert.add_argument("input", metavar="IN", help="a .glb or .gltf file")
    convert.add_argument("-o", "--output", required=True, metavar="OUT", help="output .snw")
    add_pipeline_options(convert)
    convert.add_argument("--scene", type=int, metavar="N",
                         help="the scene to convert (default: the file's default scene)")
    convert.set_defaults(func=functools.partial(guarded, _convert))
    info = commands.add_parser("info", help="describe a .glb/.gltf file")
    info.add_argument("file", metavar="FILE")
    info.set_defaults(func=functools.partial(guarded, _info))


def _convert(options: argparse.Namespace) -> int:
    report = convert_file(options.input, options.output, scene=options.scene,
                          **pipeline_settings(options))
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


DESCRIPTION = "convert glTF 2.0 (.glb/.gltf) files to .snw, describe them"

main = plugin_main("sinewy-gltf", DESCRIPTION, add_commands)
"""Entry point of the ``sinewy-gltf`` console script (the commands of ``sinewy gltf``)."""


if __name__ == "__main__":
    sys.exit(main())
