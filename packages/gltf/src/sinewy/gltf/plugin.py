"""The gltf plugin: ``sinewy gltf convert|info`` on the engine command line (also
``sinewy-gltf``). The converter is offline tooling: it adds no systems or resources to an App.
"""

from __future__ import annotations

import argparse

from sinewy.core.console import add_plugin_commands
from sinewy.core.plugin import Plugin, hookimpl

from .cli import DESCRIPTION, add_commands


class GltfPlugin(Plugin):
    """Adds the ``sinewy gltf`` command (glTF/GLB -> .snw conversion and descriptions);
    ``sinewy convert`` (sinewy-offline's) finds this front-end by its entry point."""

    name = "gltf"
    distribution = "sinewy-gltf"

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """Add ``sinewy gltf convert|info``."""
        add_plugin_commands(subparsers, "gltf", DESCRIPTION, add_commands)
