"""Text of ``sinewy convert --report`` (and each front-end's) and the progress bar of a batch."""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

from .skins import MAX_INFLUENCES


def _size(count: float) -> str:
    return f"{count / 1024:.1f} KiB" if count >= 1024 else f"{count:.0f} B"


def _saving(before: float, after: float) -> str:
    if before <= 0:
        return "n/a"
    change = 100.0 * (1.0 - after / before)
    return f"{change:.1f}% saved" if change >= 0 else f"{-change:.1f}% more"


def format_report(report: dict[str, Any]) -> str:
    """The steps of one conversion with their measured effect on this file."""
    if report.get("cached"):
        return f"{report['source']}: unchanged, kept {report['output']} (cache hit)"
    lines = [f"{report['source']} -> {report['output']}"]
    lines += [f"  warning: {w}" for w in report["warnings"]]
    d = report["dedup"]
    lines.append(f"  vertex de-duplication: {d['corners']} corners -> {d['vertices']} vertices, "
                 f"{_size(d['bytes_before'])} -> {_size(d['bytes_after'])} "
                 f"({_saving(d['bytes_before'], d['bytes_after'])})")
    lines += _influence_lines(report["influences"])
    b = report["inverse_bind"]
    lines.append(f"  merged inverse bind: {b['clusters']} clusters x 2 matrices -> {b['bones']} "
                 f"matrices, {_size(b['bytes_before'])} -> {_size(b['bytes_after'])} "
                 f"({_saving(b['bytes_before'], b['bytes_after'])})")
    m = report["materials"]
    if m["materials"]:
        lines.append(f"  materials: {m['materials']}, base colour textures: {m['images']} "
                     f"images, {_size(m['image_bytes'])}")
    blend = report["blend_shapes"]
    if blend["channels"]:
        lines.append(f"  blend shapes: {blend['channels']} channels, {blend['deltas']} vertex "
                     "deltas")
    for clip in report["clips"]:
        lines.append(f"  clip {clip['clip']!r}: {clip['frames']} frames x {clip['nodes']} nodes, "
                     f"raw float32 TRS {_size(clip['bytes_raw'])}")
        if clip.get("weight_tracks"):
            lines.append(f"    blend weights: {clip['weight_tracks']} tracks, "
                         f"{clip['weight_keys']} keys")
        lossless = clip.get("lossless")
        if lossless:
            lines.append(f"    constant and rest-pose tracks dropped: {lossless['tracks_in']} -> "
                         f"{lossless['tracks_out']} tracks, {_size(lossless['bytes_raw'])} -> "
                         f"{_size(lossless['bytes_stored'])} "
                         f"({_saving(lossless['bytes_raw'], lossless['bytes_stored'])})")
        before = lossless["bytes_stored"] if lossless else clip["bytes_raw"]
        unquantised = clip.get("unquantised", clip if clip["quantised"] == 0 else None)
        if unquantised is not None:
            lines.append(f"    key reduction: {unquantised['tracks_out']} tracks "
                         f"({unquantised['rotation_only']} nodes rotation-only, "
                         f"{unquantised['constant']} constant), {unquantised['keys_out']} of "
                         f"{unquantised['keys_in']} keys, {_size(before)} -> "
                         f"{_size(unquantised['bytes_stored'])} "
                         f"({_saving(before, unquantised['bytes_stored'])}), max error "
                         f"{unquantised['max_error_mm']:.4f} mm")
            before = unquantised["bytes_stored"]
        if clip["quantised"]:
            lines.append(f"    quantisation: {clip['quantised']} of {clip['tracks_out']} tracks "
                         f"quantised, {_size(before)} -> {_size(clip['bytes_stored'])} "
                         f"({_saving(before, clip['bytes_stored'])}), max error "
                         f"{clip['max_error_mm']:.4f} mm")
    s = report["size"]
    lines.append(f"  final size: {_size(s['snw'])}; source {_size(s['source'])} "
                 f"({_saving(s['source'], s['snw'])}); raw float32 TRS keys {_size(s['raw_trs'])}")
    return "\n".join(lines)


def _influence_lines(w: dict[str, Any]) -> list[str]:
    widths = sorted(set(w["stored_widths"]))
    stored = f", stored {' and '.join(map(str, widths))} per vertex" if widths else ""
    lines = [f"  top-{w['kept']} weights: up to {w['max_per_vertex']} influences per vertex"
             f"{stored}, {_size(w['bytes_before'])} -> {_size(w['bytes_after'])} "
             f"({_saving(w['bytes_before'], w['bytes_after'])})"]
    for mesh in w["meshes"]:
        if mesh["vertices_cut"]:
            lines.append(f"    mesh {mesh['mesh']!r}: {mesh['vertices_cut']} of "
                         f"{mesh['vertices']} vertices lost influences, error "
                         f"{mesh['rest_mm']:.3f} mm at rest, {mesh['clips_mm']:.3f} mm over the "
                         "clips")
    if any(m["vertices_cut"] for m in w["meshes"]) and w["kept"] < MAX_INFLUENCES:
        keep = min(w["max_per_vertex"], MAX_INFLUENCES)
        kept = "every influence" if keep == w["max_per_vertex"] else f"the top {keep}"
        lines.append(f"    --influences {keep} keeps {kept}")
    return lines


def progress(items: Iterable[Any], total: int) -> Iterable[Any]:
    """``items`` with a progress bar on stderr (tqdm) when there are several and stderr is a
    terminal."""
    if total < 2 or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, unit="file", file=sys.stderr)
