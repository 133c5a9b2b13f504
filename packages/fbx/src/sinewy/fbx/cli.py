"""``sinewy fbx`` / ``sinewy-fbx``: ``convert IN... -o OUT`` and ``info FILE.fbx``. Errors are one
line each."""

from __future__ import annotations

import argparse
import functools
import json
import sys
from collections.abc import Callable, Iterable
from typing import Any

from sinewy.core.console import plugin_main

from .errors import FbxError
from .worker import TASK_TIMEOUT

# The converter (numpy, ufbx's reader, the reduction) is imported by the commands that run it,
# not to build the parser: ``sinewy-fbx --help`` starts in a fraction of the time.


def add_commands(commands: Any) -> None:
    """Add ``convert`` and ``info`` to an argparse sub-parser set."""
    convert = commands.add_parser("convert", help="convert FBX files or folders to .snw")
    convert.add_argument("inputs", nargs="+", metavar="IN", help="FBX files or folders")
    convert.add_argument("-o", "--output", required=True, metavar="OUT",
                         help="output .snw (one input file) or folder (mirrors input names)")
    convert.add_argument("--max-error", type=float, default=0.1, metavar="MM",
                         help="largest animation error in mm (0: keep every key; default 0.1)")
    convert.add_argument("--influences", type=int, default=4, metavar="N",
                         help="skin influences kept per vertex (1..8, default 4; a skin "
                              "keeping more than 4 is stored 8 wide); --report shows the cost")
    convert.add_argument("--texture-dir", metavar="DIR",
                         help="also look for texture files here (else only inside each FBX's "
                              "folder)")
    convert.add_argument("--no-quantise", action="store_true", help="store keys as float32")
    convert.add_argument("--corner-map", action="store_true",
                         help="also store each mesh's source-corner map (for comparing with "
                              "the authoring tool's per-corner exports)")
    convert.add_argument("--report", action="store_true",
                         help="print each step and its measured effect")
    convert.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                         help="local worker processes (default 1)")
    convert.add_argument("--scheduler", metavar="ADDRESS",
                         help="convert on a Dask distributed cluster at ADDRESS (needs the "
                              "[dask] extra)")
    convert.add_argument("--timeout", type=float, default=TASK_TIMEOUT, metavar="SECONDS",
                         help="longest a file may take on a worker, with -j or --scheduler "
                              f"(default {TASK_TIMEOUT:g})")
    convert.set_defaults(func=functools.partial(_guarded, _convert))
    info = commands.add_parser("info", help="describe an FBX file")
    info.add_argument("file", metavar="FILE.fbx")
    info.add_argument("--json", action="store_true", help="print JSON")
    info.set_defaults(func=functools.partial(_guarded, _info))


def _progress(items: Iterable[Any], total: int) -> Iterable[Any]:
    if total < 2 or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, unit="file", file=sys.stderr)


def _convert(options: argparse.Namespace) -> int:
    from .batch import convert_batch
    from .report import format_report

    results = convert_batch(
        options.inputs, options.output, jobs=options.jobs, scheduler=options.scheduler,
        timeout=options.timeout, progress=_progress, max_error_mm=options.max_error,
        influences=options.influences, quantise=not options.no_quantise,
        corner_map=options.corner_map, detailed=options.report,
        **({"texture_dir": options.texture_dir} if options.texture_dir else {}),
    )
    failed = 0
    for result in results:
        if "error" in result:
            failed += 1
            print(f"error: {result['error']}", file=sys.stderr)
        elif options.report:
            print(format_report(result))
    converted = sum(1 for r in results if "error" not in r and not r.get("cached"))
    cached = sum(1 for r in results if r.get("cached"))
    if len(results) != 1 or failed:
        print(f"{converted} converted, {cached} unchanged, {failed} failed", file=sys.stderr)
    return 1 if failed else 0


def _info(options: argparse.Namespace) -> int:
    from .adapter import read_info
    from .report import format_info

    info = read_info(options.file)
    print(json.dumps(info, indent=2) if options.json else format_info(options.file, info))
    return 0


def _guarded(command: Callable[[argparse.Namespace], int], options: argparse.Namespace) -> int:
    """Run a command; every failure is one line on stderr and a non-zero exit status."""
    try:
        return command(options)
    except FbxError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        raise  # console_main ends quietly
    except OSError as error:
        where = f"{error.filename}: " if error.filename else ""
        print(f"error: {where}{error.strerror or error}", file=sys.stderr)
        return 1


DESCRIPTION = "convert FBX files to .snw, describe FBX files"

main = plugin_main("sinewy-fbx", DESCRIPTION, add_commands)
"""Entry point of the ``sinewy-fbx`` console script (the commands of ``sinewy fbx``)."""


if __name__ == "__main__":
    sys.exit(main())
