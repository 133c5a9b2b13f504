"""Plumbing shared by the console scripts (``sinewy``, ``sinewy-fbx``, ``sinewy-anim``).

A plugin with commands offers them one way: ``sinewy <plugin> COMMAND`` through its
``sinewy_cli_commands`` hook (``add_plugin_commands``), and the same parser as its own console
script ``sinewy-<plugin> COMMAND`` (``plugin_main``), which starts without loading the other
plugins (for scripts, batch jobs and worker machines).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
from collections.abc import Callable, Sequence

Main = Callable[[Sequence[str] | None], int]

#: The status of a command whose reader went away (128 + SIGPIPE, as a shell reports it).
BROKEN_PIPE = 141


def console_main(main: Main) -> Main:
    """Wrap a command's ``main(argv) -> status`` so its output is flushed inside, and a reader
    that went away (``sinewy asset info x.snw | head -1``) ends the command quietly with
    ``BROKEN_PIPE`` instead of a BrokenPipeError trace at exit."""

    @functools.wraps(main)
    def wrapper(argv: Sequence[str] | None = None) -> int:
        try:
            status = main(argv)
            sys.stdout.flush()
            return status
        except BrokenPipeError:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return BROKEN_PIPE

    return wrapper


AddCommands = Callable[[argparse._SubParsersAction], None]
"""A plugin's ``add_commands(subparsers)``: adds its sub-commands, each with a
``func(options) -> status`` default that reports its own errors in one line."""


def add_plugin_commands(
    subparsers: argparse._SubParsersAction, name: str, description: str,
    add_commands: AddCommands,
) -> None:
    """Add ``sinewy <name> COMMAND`` for a plugin's ``sinewy_cli_commands`` hook (the one
    pattern for a plugin's commands; its ``sinewy-<name>`` script is ``plugin_main``)."""
    group = subparsers.add_parser(name, help=description, description=description)
    add_commands(group.add_subparsers(dest=f"{name}_command", metavar="COMMAND", required=True))


def plugin_main(prog: str, description: str, add_commands: AddCommands) -> Main:
    """The ``main`` of a plugin's console script ``prog`` (``sinewy-<name>``): the same commands
    as ``sinewy <name>``, without loading the engine's other plugins."""

    @console_main
    def main(argv: Sequence[str] | None = None) -> int:
        parser = argparse.ArgumentParser(prog=prog, description=description)
        add_commands(parser.add_subparsers(dest="command", metavar="COMMAND", required=True))
        options = parser.parse_args(argv)
        return options.func(options)

    return main
