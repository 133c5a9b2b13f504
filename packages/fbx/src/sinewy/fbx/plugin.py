"""The fbx plugin: ``sinewy fbx convert|info`` on the engine command line (as ``sinewy-fbx``).

The converter is offline tooling: it adds no systems or resources to an App.
"""

from __future__ import annotations

import argparse
from importlib import metadata

from sinewy.core.app import Plugin, hookimpl

from .cli import add_commands


class FbxPlugin(Plugin):
    """Adds the ``sinewy fbx`` command (FBX -> .snw conversion and FBX descriptions)."""

    version = metadata.version("sinewy-fbx")

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """Add ``sinewy fbx convert|info``."""
        fbx = subparsers.add_parser("fbx", help="convert FBX files to .snw, describe FBX files")
        add_commands(fbx.add_subparsers(dest="fbx_command", metavar="COMMAND", required=True))
