"""Plumbing shared by the console scripts (``sinewy``, ``sinewy-fbx``, ``sinewy-anim``)."""

from __future__ import annotations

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
