"""The fbx plugin: ``sinewy fbx convert|info`` on the engine command line (also ``sinewy-fbx``).

The converter is offline tooling: it adds no systems or resources to an App.
"""

from __future__ import annotations

import argparse

from sinewy.core.console import add_plugin_commands
from sinewy.core.plugin import Plugin, hookimpl

from .cli import DESCRIPTION, add_commands


class FbxPlugin(Plugin):
    """Adds the ``sinewy fbx`` command (FBX -> .snw conversion and FBX descriptions)."""

    name = "fbx"
    distribution = "sinewy-fbx"

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """Add ``sinewy fbx convert|info``."""
        add_plugin_commands(subparsers, "fbx", DESCRIPTION, add_commands)
