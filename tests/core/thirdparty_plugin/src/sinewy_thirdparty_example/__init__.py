"""A third-party sinewy plugin, installed into the test environment to prove entry-point discovery.

It counts the frames it sees (a ``FrameCounter`` resource updated by a RENDER system), records
which hooks ran, adds ``sinewy run --greeting TEXT`` and the command ``sinewy example-hello``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field

from sinewy.core.app import App, Stage
from sinewy.core.plugin import Plugin, hookimpl


@dataclass
class FrameCounter:
    """Frames rendered, hooks seen in order, and the ``--greeting`` given to ``sinewy run``."""

    frames: int = 0
    hooks: list[str] = field(default_factory=list)
    greeting: str | None = None


def count_frame(app: App) -> None:
    app.resource(FrameCounter).frames += 1


class ExamplePlugin(Plugin):
    """Counts frames; its version comes from its distribution's package metadata."""

    name = "thirdparty-example"
    distribution = "sinewy-thirdparty-example"
    requires = ("core",)

    @hookimpl
    def sinewy_build(self, app: App) -> None:
        app.insert_resource(FrameCounter(hooks=["build"]))
        app.add_system(count_frame, Stage.RENDER)

    @hookimpl
    def sinewy_startup(self, app: App) -> None:
        app.resource(FrameCounter).hooks.append("startup")

    @hookimpl
    def sinewy_shutdown(self, app: App) -> None:
        counter = app.resource(FrameCounter)
        counter.hooks.append("shutdown")
        if counter.greeting:
            print(f"{counter.greeting} after {counter.frames} frames")

    @hookimpl
    def sinewy_run_options(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--greeting", help="printed with the frame count at shutdown")

    @hookimpl
    def sinewy_configure(self, app: App, options: argparse.Namespace) -> None:
        app.resource(FrameCounter).greeting = options.greeting

    @hookimpl
    def sinewy_cli_commands(self, subparsers: argparse._SubParsersAction) -> None:
        hello = subparsers.add_parser("example-hello", help="say hello (third-party example)")
        hello.add_argument("who", nargs="?", default="world")
        hello.set_defaults(func=lambda options: print(f"hello, {options.who}") or 0)
