"""``sinewy convert IN... -o OUT``: each input file converted by the front-end its extension
names (``.fbx``: sinewy-fbx; ``.glb``/``.gltf``: this one); a folder's files of those kinds
(recursively) mirror into ``OUT``. It lives here until the offline pipeline has its own
distribution (both front-ends are installed with this one)."""

from __future__ import annotations

import argparse
import functools
import os
import sys
from pathlib import Path
from typing import Any

from sinewy.fbx import adapter as fbx_adapter
from sinewy.fbx import convert as fbx_convert
from sinewy.fbx.errors import FbxError
from sinewy.fbx.report import format_report
from sinewy.fbx.scene import RawScene
from sinewy.fbx.worker import IsolatedWorker

from . import convert as gltf_convert
from .extraction import read_scene
from .merge import cut_clips, merge_clips, parse_cut

SUFFIXES = (".fbx", ".glb", ".gltf")


def plan(inputs: list[str | os.PathLike[str]], out: str | os.PathLike[str]
         ) -> list[tuple[Path, Path]]:
    """(source, output) pairs: a folder's ``.fbx``/``.glb``/``.gltf`` files mirror into
    ``out``; one input file goes to ``out`` itself when it ends in ``.snw``."""
    out = Path(out)
    pairs: list[tuple[Path, Path]] = []
    for item in map(Path, inputs):
        if item.is_dir():
            found = sorted(p for p in item.rglob("*") if p.suffix.lower() in SUFFIXES
                           and p.is_file())
            if not found:
                raise FbxError(f"{item}: no .fbx, .glb or .gltf files in this folder")
            pairs += [(p, out / p.relative_to(item).with_suffix(".snw")) for p in found]
            continue
        if item.suffix.lower() not in SUFFIXES:
            raise FbxError(f"{item}: extension {item.suffix or '(none)'!r}, expected one of "
                           f"{', '.join(SUFFIXES)}")
        if len(inputs) == 1 and out.suffix.lower() == ".snw":
            pairs.append((item, out))
        else:
            pairs.append((item, out / item.with_suffix(".snw").name))
    outputs: dict[Path, Path] = {}
    for src, dst in pairs:
        if dst in outputs:
            raise FbxError(f"{src}: output {dst} would also be written from {outputs[dst]}")
        outputs[dst] = src
    return pairs


def _read(path: Path, worker: IsolatedWorker | None, scene: int | None) -> RawScene:
    """The raw scene of one file, read by the front-end its extension names."""
    if path.suffix.lower() == ".fbx":
        return fbx_adapter.read_scene(path, worker=worker)
    if path.suffix.lower() in (".glb", ".gltf"):
        return read_scene(path, scene=scene)
    raise FbxError(f"{path}: extension {path.suffix or '(none)'!r}, expected one of "
                   f"{', '.join(SUFFIXES)}")


def convert_with_clips(src: Path, dst: Path, clip_files: list[Path], *,
                       clip_names: list[str] | None = None, cuts: list[str] | None = None,
                       worker: IsolatedWorker | None = None, scene: int | None = None,
                       max_error_mm: float = 0.1, influences: int = 4, quantise: bool = True,
                       corner_map: bool = False, detailed: bool = False) -> dict[str, Any]:
    """Convert ``src`` with the clips of ``clip_files`` merged onto its skeleton
    (``merge.merge_clips``), then clips cut out of takes (``cuts``: ``NAME=CLIP:FIRST-LAST``,
    ``merge.cut_clips``); the report's ``merged_clips`` says, per merged clip, which nodes it
    lacked and where its rest pose differed."""
    options = fbx_convert._options(max_error_mm, influences, quantise, corner_map)
    try:
        shas = [fbx_convert.file_sha256(p) for p in (src, *clip_files)]
    except OSError as error:
        raise FbxError(f"{error.filename}: cannot read: {error.strerror or error}") from None
    if clip_names and len(clip_names) != len(clip_files):
        raise FbxError(f"--clip-name: {len(clip_names)} names for {len(clip_files)} clip "
                       "files, expected one per file")
    options["clips"] = [[name, sha] for name, sha in zip(
        clip_names or [p.stem for p in clip_files], shas[1:], strict=True)]
    try:
        parsed = [parse_cut(text) for text in cuts or []]
    except ValueError as error:
        raise FbxError(str(error)) from None
    if parsed:
        options["cuts"] = [list(cut) for cut in parsed]
    character = _read(src, worker, scene)
    sources = [(path, _read(path, worker, None)) for path in clip_files]
    try:
        raw, reports = merge_clips(character, sources, clip_names)
        raw = cut_clips(raw, parsed)
    except ValueError as error:
        raise FbxError(f"{src}: --clips: {error}") from None
    version = fbx_convert.CONVERTER_VERSION if src.suffix.lower() == ".fbx" else \
        gltf_convert.CONVERTER_VERSION
    report = fbx_convert.convert_raw(raw, src, dst, sha=shas[0], options=options,
                                     version=version, detailed=detailed)
    report["merged_clips"] = reports
    return report


def read_manifest(path: Path) -> dict[str, Any]:
    """A conversion manifest (TOML): ``character``, ``output``, ``[[clips]]`` with ``file``
    (and ``name``), ``[[cuts]]`` with ``name``, ``clip``, ``first``, ``last``; paths relative
    to the manifest. Returns ``convert_with_clips``' arguments; ``FbxError`` names the field."""
    import tomllib

    try:
        data = tomllib.loads(path.read_text())
    except OSError as error:
        raise FbxError(f"{path}: cannot read: {error.strerror or error}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise FbxError(f"{path}: not valid TOML ({error})") from None

    def text(table: dict[str, Any], key: str, where: str) -> str:
        value = table.get(key)
        if not isinstance(value, str) or not value:
            raise FbxError(f"{path}: {where}{key}: expected a string")
        return value

    folder = path.parent
    clips = data.get("clips", [])
    cuts = data.get("cuts", [])
    if not isinstance(clips, list) or not all(isinstance(c, dict) for c in clips) or \
            not isinstance(cuts, list) or not all(isinstance(c, dict) for c in cuts):
        raise FbxError(f"{path}: clips / cuts: expected arrays of tables ([[clips]], [[cuts]])")
    names = [c.get("name") for c in clips]
    if any(n is not None for n in names) and not all(isinstance(n, str) and n for n in names):
        raise FbxError(f"{path}: clips.name: expected a name for every clip file or none")
    for i, cut in enumerate(cuts):
        for key in ("first", "last"):
            if isinstance(cut.get(key), bool) or not isinstance(cut.get(key), int):
                raise FbxError(f"{path}: cuts[{i}].{key}: expected a whole number (frame)")
    return {
        "src": folder / text(data, "character", ""),
        "dst": folder / text(data, "output", ""),
        "clip_files": [folder / text(c, "file", f"clips[{i}].") for i, c in enumerate(clips)],
        "clip_names": names if all(isinstance(n, str) for n in names) and names else None,
        "cuts": [f"{text(c, 'name', f'cuts[{i}].')}={text(c, 'clip', f'cuts[{i}].')}:"
                 f"{c['first']}-{c['last']}" for i, c in enumerate(cuts)],
    }


def convert_any(src: Path, dst: Path, *, worker: IsolatedWorker | None = None,
                **options: Any) -> dict[str, Any]:
    """Convert one file with the front-end its extension names."""
    if src.suffix.lower() == ".fbx":
        options.pop("scene", None)
        return fbx_convert.convert_file(src, dst, worker=worker, **options)
    return gltf_convert.convert_file(src, dst, **options)


def add_convert(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sinewy convert``."""
    parser = subparsers.add_parser("convert", help="convert .fbx/.glb/.gltf files or folders "
                                                   "to .snw (the front-end by extension)")
    parser.add_argument("inputs", nargs="*", metavar="IN", help="files or folders")
    parser.add_argument("--manifest", type=Path, metavar="FILE.toml",
                        help="a character, its clip files and cuts, and the output, in TOML "
                             "(docs/gltf.md); instead of IN and -o")
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="output .snw (one input file) or folder (mirrors input names)")
    parser.add_argument("--max-error", type=float, default=0.1, metavar="MM",
                        help="largest animation error in mm (0: keep every key; default 0.1)")
    parser.add_argument("--influences", type=int, default=4, metavar="N",
                        help="skin influences kept per vertex (1..8, default 4)")
    parser.add_argument("--no-quantise", action="store_true", help="store keys as float32")
    parser.add_argument("--corner-map", action="store_true",
                        help="also store each mesh's source-corner map")
    parser.add_argument("--scene", type=int, metavar="N",
                        help="glTF: the scene to convert (default: the file's default scene)")
    parser.add_argument("--clips", nargs="+", type=Path, metavar="FILE",
                        help="animation-only files whose clips join the one input's skeleton "
                             "(matched by node name); each clip takes its file's name")
    parser.add_argument("--clip-name", nargs="+", metavar="NAME",
                        help="names for the --clips files' clips, one per file, in order")
    parser.add_argument("--cut", action="append", metavar="NAME=CLIP:FIRST-LAST",
                        help="a clip NAME cut out of clip CLIP (a name or unique part) by "
                             "source frames FIRST..LAST; the cut take is dropped (repeatable)")
    parser.add_argument("--report", action="store_true", help="print each file's report")
    parser.set_defaults(func=functools.partial(_guarded, _convert))


def _convert(options: argparse.Namespace) -> int:
    if options.manifest is not None:
        if options.inputs or options.output or options.clips or options.cut:
            raise FbxError("--manifest: expected no IN, -o, --clips or --cut beside it")
        return _with_clips(options, **read_manifest(options.manifest))
    if not options.inputs or not options.output:
        raise FbxError("convert: expected IN... and -o OUT (or --manifest FILE.toml)")
    pairs = plan(options.inputs, options.output)
    if options.clip_name and not options.clips:
        raise FbxError("--clip-name: expected --clips FILE... to name")
    if options.clips or options.cut:
        if len(pairs) != 1:
            raise FbxError("--clips / --cut: expected one input file (the character)")
        return _with_clips(options, *pairs[0], list(options.clips or []),
                           clip_names=options.clip_name, cuts=options.cut)
    failed = cached = 0
    settings = {"max_error_mm": options.max_error, "influences": options.influences,
                "quantise": not options.no_quantise, "corner_map": options.corner_map,
                "detailed": options.report, "use_cache": True, "scene": options.scene}
    with IsolatedWorker() as worker:
        for src, dst in pairs:
            try:
                report = convert_any(src, dst, worker=worker, **settings)
            except FbxError as error:
                failed += 1
                print(f"error: {error}", file=sys.stderr)
                continue
            cached += bool(report.get("cached"))
            if options.report and not report.get("cached"):
                print(format_report(report))
    if len(pairs) != 1 or failed:
        print(f"{len(pairs) - failed - cached} converted, {cached} unchanged, {failed} failed",
              file=sys.stderr)
    return 1 if failed else 0


def _with_clips(options: argparse.Namespace, src: Path, dst: Path, clip_files: list[Path],
                **clips: Any) -> int:
    """``convert_with_clips`` with the command line's options; its warnings on stderr."""
    with IsolatedWorker() as worker:
        report = convert_with_clips(src, dst, clip_files, worker=worker, scene=options.scene,
                                    max_error_mm=options.max_error,
                                    influences=options.influences,
                                    quantise=not options.no_quantise,
                                    corner_map=options.corner_map, detailed=options.report,
                                    **clips)
    for line in report["warnings"]:
        print(f"warning: {line}", file=sys.stderr)
    if options.report:
        print(format_report(report))
    return 0


def _guarded(command: Any, options: argparse.Namespace) -> int:
    try:
        return command(options)
    except FbxError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
