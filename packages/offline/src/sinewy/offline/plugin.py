"""The offline plugin: ``sinewy convert`` on the engine command line, each file converted by
the front-end its extension names. The pipeline is offline tooling: it adds no systems or
resources to an App.
"""

from __future__ import annotations

import argparse

from sinewy.core.plugin import Plugin, hookimpl

from .cli import add_convert


class OfflinePlugin(Plugin):
    """Adds ``sinewy convert`` (any installed front-end, by extension)."""

    name = "offline"
    distribution = "sinewy-offline"

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        """Add ``sinewy convert``."""
        add_convert(subparsers)
