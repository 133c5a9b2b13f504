"""Several sources into one asset: the clips of animation-only files (one FBX per Mixamo
motion, say) taken onto a character's skeleton, matched by node name.

A merged clip drives every character node whose name the clip's file has (its values there,
key for key); a character node the file lacks keeps its rest pose and is reported, as is a
matched node whose rest pose in the clip's file differs from the character's beyond
``REST_TOLERANCE`` (the clip then moves it from another rest). Clip names are their file's name
(``walk.fbx`` -> ``walk``; ``walk/Take 001`` where the file has several clips) unless renamed.
Blend shape weights of merged clips stay at the character's rest weights. Clips can also be cut
out of one long take by frame range (``cut_clips``). ``convert_with_clips`` does both for
``sinewy convert --clips/--cut`` and its TOML manifest (``read_manifest``), each file read by
the front-end its extension names.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from . import convert as pipeline
from .cache import file_sha256
from .errors import ConvertError
from .frontends import frontend_for
from .scene import RawScene
from .worker import IsolatedWorker

#: Rest-pose differences reported: translation (m) and rotation (radians), scale (ratio).
REST_TOLERANCE = {"translation": 1e-4, "rotation": 1e-3, "scale": 1e-4}


def _rest_differences(character: RawScene, source: RawScene, pairs: list[tuple[int, int]]
                      ) -> list[str]:
    ours, theirs = character.nodes, source.nodes
    problems = []
    for row, column in pairs:
        name = ours.names[row]
        moved = float(np.linalg.norm(ours.translation[row] - theirs.translation[column]))
        dot = abs(float(np.dot(ours.rotation[row], theirs.rotation[column])))
        turned = 2.0 * float(np.arccos(min(1.0, dot)))
        scaled = float(np.abs(ours.scale[row] / np.where(theirs.scale[column] == 0, 1,
                                                           theirs.scale[column]) - 1).max())
        for what, gap in (("translation", moved), ("rotation", turned), ("scale", scaled)):
            if gap > REST_TOLERANCE[what]:
                problems.append(f"{name} ({what} {gap:.3g})")
    return problems


def merge_clips(character: RawScene, sources: list[tuple[Path, RawScene]],
                names: list[str] | None = None) -> tuple[RawScene, list[dict[str, Any]]]:
    """``character`` with the clips of each source appended (its own clips first), and a
    report per merged clip: its name, source, the character nodes it lacks and the matched
    nodes whose rest differs. ``names`` renames the sources' clips, one per source file."""
    if names and len(names) != len(sources):
        raise ValueError(f"{len(names)} clip names for {len(sources)} clip files: expected one "
                         "per file")
    nodes = character.nodes
    rest = np.concatenate([np.zeros(0, np.float32), *(
        m.morph_targets.channel_weights for m in character.meshes
        if m.morph_targets is not None)])
    clips = list(character.clips)
    reports = []
    taken = {clip.name for clip in clips}
    for number, (path, source) in enumerate(sources):
        columns = {name: j for j, name in enumerate(source.nodes.names)}
        pairs = [(row, columns[name]) for row, name in enumerate(nodes.names)
                 if name in columns]
        missing = [name for name in nodes.names if name not in columns]
        differs = _rest_differences(character, source, pairs)
        base = names[number] if names else path.stem
        for clip in source.clips:
            name = base if len(source.clips) == 1 else f"{base}/{clip.name}"
            if name in taken:
                raise ValueError(f"{path}: clip name {name!r} is taken (rename it with "
                                 "--clip-name)")
            taken.add(name)
            frames = len(clip.translation)
            merged = {key: np.repeat(getattr(nodes, key)[None], frames, axis=0)
                      for key in ("translation", "rotation", "scale")}
            rows = [r for r, _ in pairs]
            cols = [c for _, c in pairs]
            for key, values in merged.items():
                values[:, rows] = getattr(clip, key)[:, cols]
            clips.append(replace(clip, name=name, **merged,
                                 weights=np.repeat(rest[None], frames, axis=0)))
            reports.append({"clip": name, "source": str(path), "missing_nodes": missing,
                            "rest_differences": differs, "matched_nodes": len(pairs)})
    warnings = list(character.warnings)
    for report in reports:
        if report["missing_nodes"]:
            warnings.append(f"clip {report['clip']!r}: {len(report['missing_nodes'])} nodes of "
                            f"the character are not in {report['source']} (held at rest): "
                            f"{', '.join(report['missing_nodes'][:8])}")
        if report["rest_differences"]:
            warnings.append(f"clip {report['clip']!r}: rest pose differs from the character's "
                            f"at {', '.join(report['rest_differences'][:8])}")
    return replace(character, clips=clips, warnings=warnings), reports


def parse_cut(text: str) -> tuple[str, str, int, int]:
    """``NAME=CLIP:FIRST-LAST`` -> (name, clip, first, last); ``ValueError`` says what is
    expected."""
    name, equals, rest = text.partition("=")
    clip, colon, span = rest.rpartition(":")
    first, dash, last = span.partition("-")
    if not (equals and colon and dash and name and clip and first.isdigit() and
            last.isdigit() and int(first) < int(last)):
        raise ValueError(f"--cut {text!r}: expected NAME=CLIP:FIRST-LAST (source frames, "
                         "FIRST < LAST)")
    return name, clip, int(first), int(last)


def cut_clips(raw: RawScene, cuts: list[tuple[str, str, int, int]]) -> RawScene:
    """Clips cut out of longer takes by source frame range (``FIRST..LAST`` inclusive, at the
    take's ``source_fps``), named ``NAME``; a take that is cut is dropped."""
    taken = {clip.name for clip in raw.clips}
    made, used = [], set()
    for name, wanted, first, last in cuts:
        matches = [c for c in raw.clips if c.name == wanted] or \
            [c for c in raw.clips if wanted in c.name]
        if len(matches) != 1:
            raise ValueError(f"--cut {name}: clip {wanted!r} names {len(matches)} of the clips "
                             f"{sorted(taken)}, expected one")
        take = matches[0]
        start = round(first / take.source_fps * take.sample_rate)
        end = round(last / take.source_fps * take.sample_rate)
        if end >= len(take.translation):
            raise ValueError(f"--cut {name}: frame {last} is past the end of {take.name!r} "
                             f"({take.duration * take.source_fps:.0f} source frames)")
        if name in taken - {take.name} or any(c.name == name for c in made):
            raise ValueError(f"--cut {name}: the clip name is taken")
        span = slice(start, end + 1)
        made.append(replace(take, name=name, start_time=take.start_time + start /
                            take.sample_rate, duration=(end - start) / take.sample_rate,
                            translation=take.translation[span], rotation=take.rotation[span],
                            scale=take.scale[span], weights=take.weights[span]))
        used.add(take.name)
    return replace(raw, clips=[c for c in raw.clips if c.name not in used] + made)


def _read(path: Path, worker: IsolatedWorker | None, scene: int | None) -> RawScene:
    """The raw scene of one file, read by the front-end its extension names."""
    frontend = frontend_for(path)
    return frontend.read_scene(path, **frontend.accepted({"worker": worker, "scene": scene},
                                                         read=True))


def convert_with_clips(src: Path, dst: Path, clip_files: list[Path], *,
                       clip_names: list[str] | None = None, cuts: list[str] | None = None,
                       worker: IsolatedWorker | None = None, scene: int | None = None,
                       max_error_mm: float = 0.1, influences: int = 4, quantise: bool = True,
                       corner_map: bool = False, detailed: bool = False) -> dict[str, Any]:
    """Convert ``src`` with the clips of ``clip_files`` merged onto its skeleton
    (``merge_clips``), then clips cut out of takes (``cuts``: ``NAME=CLIP:FIRST-LAST``,
    ``cut_clips``); the report's ``merged_clips`` says, per merged clip, which nodes it
    lacked and where its rest pose differed."""
    options = pipeline.check_options(max_error_mm, influences, quantise, corner_map)
    try:
        shas = [file_sha256(p) for p in (src, *clip_files)]
    except OSError as error:
        raise ConvertError(f"{error.filename}: cannot read: {error.strerror or error}"
                           ) from None
    if clip_names and len(clip_names) != len(clip_files):
        raise ConvertError(f"--clip-name: {len(clip_names)} names for {len(clip_files)} clip "
                           "files, expected one per file")
    options["clips"] = [[name, sha] for name, sha in zip(
        clip_names or [p.stem for p in clip_files], shas[1:], strict=True)]
    try:
        parsed = [parse_cut(text) for text in cuts or []]
    except ValueError as error:
        raise ConvertError(str(error)) from None
    if parsed:
        options["cuts"] = [list(cut) for cut in parsed]
    character = _read(src, worker, scene)
    sources = [(path, _read(path, worker, None)) for path in clip_files]
    try:
        raw, reports = merge_clips(character, sources, clip_names)
        raw = cut_clips(raw, parsed)
    except ValueError as error:
        raise ConvertError(f"{src}: --clips: {error}") from None
    report = pipeline.convert_raw(raw, src, dst, sha=shas[0], options=options,
                                  version=frontend_for(src).version, detailed=detailed)
    report["merged_clips"] = reports
    return report


def read_manifest(path: Path) -> dict[str, Any]:
    """A conversion manifest (TOML): ``character``, ``output``, ``[[clips]]`` with ``file``
    (and ``name``), ``[[cuts]]`` with ``name``, ``clip``, ``first``, ``last``; paths relative
    to the manifest. Returns ``convert_with_clips``' arguments; ``ConvertError`` names the
    field."""
    import tomllib

    try:
        data = tomllib.loads(path.read_text())
    except OSError as error:
        raise ConvertError(f"{path}: cannot read: {error.strerror or error}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ConvertError(f"{path}: not valid TOML ({error})") from None

    def text(table: dict[str, Any], key: str, where: str) -> str:
        value = table.get(key)
        if not isinstance(value, str) or not value:
            raise ConvertError(f"{path}: {where}{key}: expected a string")
        return value

    folder = path.parent
    clips = data.get("clips", [])
    cuts = data.get("cuts", [])
    if not isinstance(clips, list) or not all(isinstance(c, dict) for c in clips) or \
            not isinstance(cuts, list) or not all(isinstance(c, dict) for c in cuts):
        raise ConvertError(f"{path}: clips / cuts: expected arrays of tables ([[clips]], "
                           "[[cuts]])")
    names = [c.get("name") for c in clips]
    if any(n is not None for n in names) and not all(isinstance(n, str) and n for n in names):
        raise ConvertError(f"{path}: clips.name: expected a name for every clip file or none")
    for i, cut in enumerate(cuts):
        for key in ("first", "last"):
            if isinstance(cut.get(key), bool) or not isinstance(cut.get(key), int):
                raise ConvertError(f"{path}: cuts[{i}].{key}: expected a whole number (frame)")
    return {
        "src": folder / text(data, "character", ""),
        "dst": folder / text(data, "output", ""),
        "clip_files": [folder / text(c, "file", f"clips[{i}].") for i, c in enumerate(clips)],
        "clip_names": names if all(isinstance(n, str) for n in names) and names else None,
        "cuts": [f"{text(c, 'name', f'cuts[{i}].')}={text(c, 'clip', f'cuts[{i}].')}:"
                 f"{c['first']}-{c['last']}" for i, c in enumerate(cuts)],
    }
