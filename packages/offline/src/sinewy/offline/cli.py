"""``sinewy convert IN... -o OUT``: each input file converted by the front-end its extension
names (``sinewy.frontends`` entry points: ``.fbx`` sinewy-fbx, ``.glb``/``.gltf`` sinewy-gltf);
a folder's files of those kinds (recursively) mirror into ``OUT``. With ``--clips``/``--cut``
(or ``--manifest``), several sources go into one asset (``merge``). The options and the
printing every front-end's ``convert`` command shares live here too."""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ConvertError
from .worker import TASK_TIMEOUT

# The pipeline (numpy, the reduction, the front-ends) is imported by the commands that run it,
# not to build the parser: ``sinewy --help`` starts in a fraction of the time.


def add_pipeline_options(parser: argparse.ArgumentParser) -> None:
    """The options of the shared back half: error bound, influences, quantisation, report."""
    parser.add_argument("--max-error", type=float, default=0.1, metavar="MM",
                        help="largest animation error in mm (0: keep every key; default 0.1)")
    parser.add_argument("--influences", type=int, default=4, metavar="N",
                        help="skin influences kept per vertex (1..8, default 4; a skin "
                             "keeping more than 4 is stored 8 wide); --report shows the cost")
    parser.add_argument("--no-quantise", action="store_true", help="store keys as float32")
    parser.add_argument("--corner-map", action="store_true",
                        help="also store each mesh's source-corner map (for comparing with "
                             "the authoring tool's per-corner exports)")
    parser.add_argument("--report", action="store_true",
                        help="print each step and its measured effect")


def add_batch_options(parser: argparse.ArgumentParser) -> None:
    """The options of a batch: local worker processes, a Dask cluster, the task timeout."""
    parser.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                        help="local worker processes (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="convert on a Dask distributed cluster at ADDRESS (needs the "
                             "[dask] extra)")
    parser.add_argument("--timeout", type=float, default=TASK_TIMEOUT, metavar="SECONDS",
                        help="longest a file may take on a worker, with -j or --scheduler "
                             f"(default {TASK_TIMEOUT:g})")


def pipeline_settings(options: argparse.Namespace) -> dict[str, Any]:
    """``convert_file`` keywords from the options of ``add_pipeline_options``."""
    return {"max_error_mm": options.max_error, "influences": options.influences,
            "quantise": not options.no_quantise, "corner_map": options.corner_map,
            "detailed": options.report}


def run_batch(options: argparse.Namespace, frontends: Any = None, **settings: Any) -> int:
    """``convert_batch`` of ``options.inputs`` into ``options.output`` (with the batch options),
    each file's error or report printed, and a count when there are several; the exit status."""
    from .batch import convert_batch
    from .report import format_report, progress

    results = convert_batch(
        options.inputs, options.output, jobs=options.jobs, scheduler=options.scheduler,
        timeout=options.timeout, progress=progress, frontends=frontends,
        **pipeline_settings(options), **settings)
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


def guarded(command: Callable[[argparse.Namespace], int], options: argparse.Namespace) -> int:
    """Run a command; every failure is one line on stderr and a non-zero exit status."""
    try:
        return command(options)
    except ConvertError as error:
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


def add_convert(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sinewy convert``."""
    parser = subparsers.add_parser("convert", help="convert .fbx/.glb/.gltf files or folders "
                                                   "to .snw (the front-end by extension)")
    parser.add_argument("inputs", nargs="*", metavar="IN", help="files or folders")
    parser.add_argument("--manifest", type=Path, metavar="FILE.toml",
                        help="a character, its clip files and cuts, and the output, in TOML "
                             "(docs/offline.md); instead of IN and -o")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output .snw (one input file) or folder (mirrors input names)")
    add_pipeline_options(parser)
    add_batch_options(parser)
    parser.add_argument("--scene", type=int, metavar="N",
                        help="glTF: the scene to convert (default: the file's default scene)")
    parser.add_argument("--texture-dir", metavar="DIR",
                        help="FBX: also look for texture files here (else only inside each "
                             "FBX's folder)")
    parser.add_argument("--clips", nargs="+", type=Path, metavar="FILE",
                        help="animation-only files whose clips join the one input's skeleton "
                             "(matched by node name); each clip takes its file's name")
    parser.add_argument("--clip-name", nargs="+", metavar="NAME",
                        help="names for the --clips files' clips, one per file, in order")
    parser.add_argument("--cut", action="append", metavar="NAME=CLIP:FIRST-LAST",
                        help="a clip NAME cut out of clip CLIP (a name or unique part) by "
                             "source frames FIRST..LAST; the cut take is dropped (repeatable)")
    parser.set_defaults(func=functools.partial(guarded, _convert))


def _convert(options: argparse.Namespace) -> int:
    from .merge import read_manifest

    if options.manifest is not None:
        if options.inputs or options.output or options.clips or options.cut:
            raise ConvertError("--manifest: expected no IN, -o, --clips or --cut beside it")
        return _with_clips(options, **read_manifest(options.manifest))
    if not options.inputs or not options.output:
        raise ConvertError("convert: expected IN... and -o OUT (or --manifest FILE.toml)")
    if options.clip_name and not options.clips:
        raise ConvertError("--clip-name: expected --clips FILE... to name")
    if options.clips or options.cut:
        from .batch import plan_jobs

        jobs = plan_jobs(options.inputs, options.output)
        if len(jobs) != 1:
            raise ConvertError("--clips / --cut: expected one input file (the character)")
        return _with_clips(options, Path(jobs[0].src), Path(jobs[0].dst),
                           list(options.clips or []), clip_names=options.clip_name,
                           cuts=options.cut)
    extra = {"scene": options.scene} if options.scene is not None else {}
    if options.texture_dir:
        extra["texture_dir"] = options.texture_dir
    return run_batch(options, **extra)


def _with_clips(options: argparse.Namespace, src: Path, dst: Path, clip_files: list[Path],
                **clips: Any) -> int:
    """``merge.convert_with_clips`` with the command line's options; its warnings on stderr."""
    from .merge import convert_with_clips
    from .report import format_report
    from .worker import IsolatedWorker

    with IsolatedWorker() as worker:
        report = convert_with_clips(src, dst, clip_files, worker=worker, scene=options.scene,
                                    **pipeline_settings(options), **clips)
    for line in report["warnings"]:
        print(f"warning: {line}", file=sys.stderr)
    if options.report:
        print(format_report(report))
    return 0
