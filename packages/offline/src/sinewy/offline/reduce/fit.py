"""Fitting the tracks of one channel to per-frame tolerances, all tracks at once.

Each track gets the cheapest storage whose decoded values stay within its tolerance (the value
error its budget allows, ``budget.py``) at every frame: dropped (the rest pose), one key, or
quantised keys (``sinewy.core.assets.quantise``) at every frame or at the frames ``keys.py``
selects, stored as first, second or third differences (``clipcodec``), whichever costs fewest
bits; the grid step is the coarsest that keeps the tolerance (a bisection over step codes).
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import ROTATION
from sinewy.core.assets.clipcodec import (
    DELTA1,
    DELTA3,
    RAW,
    TrackData,
    bit_length,
    residual_bits,
    residuals,
    segment_widths,
    zigzag,
)
from sinewy.core.assets.quantise import (
    FOUR,
    STEP_DIVISIONS,
    dequantise,
    quantise,
    step_size,
)
from sinewy.core.tracks import interpolate

from .keys import select, value_errors

#: The largest step code (finest grid, 2^-31.9).
_FINEST = 255
#: Quantisations tried per track when searching its step.
_PROBES = 4
#: The share of the tolerance a probe aims the worst error at (rounding errors are noisy).
_AIM = 0.85
#: Codes beyond this magnitude are not stored quantised (the track keeps float32 values).
_LARGEST_CODE = 1 << 50
#: Share of the tolerance the grid may use when keys are also removed.
_KEYED_SHARE = 0.5
#: Key removal is tried on a track when at least this share of its frames could go.
_KEYED_WORTH = 0.25
#: A rotation drops a component whose magnitude stays at least this large, else keeps four.
_DROP_LEAST = 0.25


def layouts(rotations: np.ndarray) -> np.ndarray:
    """Per track of ``(F, n, 4)`` quaternions: the component to drop (the one whose smallest
    magnitude is largest) or ``FOUR`` when every component comes near 0."""
    least = np.abs(rotations).min(axis=0)  # (n, 4)
    drop = np.argmax(least, axis=1)
    return np.where(least[np.arange(len(drop)), drop] >= _DROP_LEAST, drop, FOUR)


def _quantised(values: np.ndarray, channel: int, layout: np.ndarray, step: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """Codes ``(F, n, w)`` (w: the widest layout among the tracks; a narrower track's last
    column 0) and their decoded values ``(F, n, 3|4)`` float32."""
    if channel != ROTATION:
        codes = quantise(values, channel, 0, step)
        return codes, (codes * step_size(step)[:, None]).astype(np.float32)
    codes = np.zeros(values.shape, np.int64)
    decoded = np.empty(values.shape, np.float32)
    for k in sorted(set(layout.tolist())):
        tracks = np.flatnonzero(layout == k) if len(layout) > 1 else slice(None)
        part = codes[:, tracks]
        part[..., :3 + (k == FOUR)] = quantise(values[:, tracks], channel, k, step[tracks])
        codes[:, tracks] = part
        decoded[:, tracks] = dequantise(part, channel, k, step[tracks])
    return codes, decoded


def aligned(values: np.ndarray, channel: int, layout: np.ndarray) -> np.ndarray:
    """Raw values on the hemisphere their quantised rotations decode to (the dropped component
    non-negative), so that errors are plain differences; vectors as they are."""
    if channel != ROTATION:
        return values
    dropped = np.take_along_axis(values, np.minimum(layout, 3)[None, :, None], axis=2)
    return np.where((layout < FOUR)[None, :, None] & (dropped < 0), -values, values)


def _errors(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    gap = got - want
    return np.sqrt(np.einsum("...i,...i->...", gap, gap))


def _ratio(errors: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """``errors / tolerance``, with 0 / 0 as 0 (an exact value within a zero tolerance)."""
    ratio = np.divide(errors, tolerance, out=np.full(errors.shape, np.inf),
                      where=tolerance > 0)
    ratio[(errors == 0) & (tolerance == 0)] = 0.0
    return ratio


def coarsest_steps(values: np.ndarray, tolerance: np.ndarray, channel: int,
                   layout: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per track of ``values`` ``(F, n, w)``: the coarsest step code found whose decoded values
    stay within ``tolerance`` ``(F, n)`` at every frame, and whether one does (else the track
    keeps float32 values). Starting from a step the rounding bound guarantees, a passing probe
    moves coarser by the log of the worst error's ratio to its tolerance (the error scales with
    the step), a failing one half way back to the coarsest passing step."""
    want = aligned(values, channel, layout)
    least = np.maximum(tolerance.min(axis=0), 1e-300)
    if channel != ROTATION:
        bound = least / np.sqrt(3.0)  # rounding moves each component by at most step / 2
    else:
        smallest = np.abs(want).min(axis=0)[np.arange(len(layout)), np.minimum(layout, 3)]
        bound = np.where(layout == FOUR, 0.25, 0.5 * np.maximum(smallest, 0.05)) * least
    step = np.clip(np.ceil(-8.0 * np.log2(bound)), 0, _FINEST).astype(np.int64)
    largest = np.abs(values).max(axis=(0, 2))
    best = np.full(len(layout), _FINEST + 1)  # the coarsest passing step code so far
    failed = np.full(len(layout), -1)  # the finest failing one
    for _ in range(_PROBES):
        _, decoded = _quantised(values, channel, layout, step)
        ratio = _ratio(_errors(decoded, want), tolerance).max(axis=0)
        ok = (ratio <= 1) & (largest / step_size(step) < _LARGEST_CODE)
        best = np.where(ok, np.minimum(best, step), best)
        failed = np.where(ok, failed, np.maximum(failed, step))
        move = np.ceil(STEP_DIVISIONS * np.log2(np.clip(ratio, 1e-6, 1e6) / _AIM)
                       ).astype(np.int64)
        middle = (failed + np.minimum(best, _FINEST + 1) + 1) // 2
        step = np.where(ok, step + np.minimum(move, -1), np.maximum(middle, step + 1))
        # between the two; where none lies between (best is step 0), stay at the coarsest
        step = np.clip(step, failed + 1, np.maximum(np.minimum(best - 1, _FINEST), failed + 1))
    good = best <= _FINEST
    return np.where(good, best, _FINEST), good


def delta_cost(codes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(bits, order) of the cheapest difference order for code tracks ``(..., keys, w)``: the
    first key's codes, the residuals and a byte per width."""
    keys, width = codes.shape[-2:]
    first = bit_length(zigzag(codes[..., 0, :])).sum(axis=-1) + 8 * width
    costs = []
    for order in range(DELTA1, DELTA3 + 1):
        widths = segment_widths(residuals(codes, order))
        costs.append(residual_bits(widths, keys - 1) + 8 * widths.shape[-2] * width)
    costs = np.stack(costs)
    return first + costs.min(axis=0), np.argmin(costs, axis=0) + DELTA1


def fit_channel(channel: int, nodes: np.ndarray, values: np.ndarray, rest: np.ndarray,
                tolerance: np.ndarray, quantised: bool) -> list[TrackData]:
    """The stored tracks of ``channel`` for nodes ``nodes`` (n,) with raw ``values``
    ``(F, n, w)`` (float64), rest values ``(n, w)`` and per-frame ``tolerance`` ``(F, n)``;
    dropped tracks are left out."""
    rotation = channel == ROTATION
    frames = values.shape[0]
    keep = ~np.all(value_errors(values, rest[None], rotation) <= tolerance, axis=0)
    nodes, values, tolerance = nodes[keep], values[:, keep], tolerance[:, keep]
    if not len(nodes):
        return []
    held = held_values(values, rotation)
    out = []
    constant = np.all(value_errors(held[None], values, rotation) <= 0.5 * tolerance, axis=0)
    if quantised:
        out += _constant_tracks(channel, nodes[constant], values[:, constant], held[constant],
                                tolerance[:, constant])
    else:
        out += [TrackData(int(n), channel, FOUR if rotation else 0, RAW, 0, np.zeros(1, np.int64),
                          v[None].astype(np.float32)) for n, v in zip(nodes[constant],
                                                                       held[constant],
                                                                       strict=True)]
    moving = ~constant
    if frames > 1 and moving.any():
        fit = _quantised_tracks if quantised else _float_tracks
        out += fit(channel, nodes[moving], values[:, moving], tolerance[:, moving])
    return out


def held_values(values: np.ndarray, rotation: bool) -> np.ndarray:
    """A held value per track: the middle of each component's range, or for rotations the
    normalised mean on the first key's hemisphere."""
    if not rotation:
        return 0.5 * (values.min(axis=0) + values.max(axis=0))
    sign = np.where(np.einsum("fni,ni->fn", values, values[0]) < 0, -1.0, 1.0)
    mean = (values * sign[..., None]).mean(axis=0)
    return mean / np.linalg.norm(mean, axis=1, keepdims=True)


def _constant_tracks(channel: int, nodes: np.ndarray, values: np.ndarray, held: np.ndarray,
                     tolerance: np.ndarray) -> list[TrackData]:
    """One quantised key per track at the coarsest step that keeps every frame in tolerance."""
    if not len(nodes):
        return []
    layout = (np.argmax(np.abs(held), axis=1) if channel == ROTATION
              else np.zeros(len(nodes), np.int64))
    repeated = np.broadcast_to(held[None], values.shape)
    slack = tolerance - value_errors(held[None], values, channel == ROTATION)
    step, good = coarsest_steps(np.ascontiguousarray(repeated[:1]), slack.min(axis=0)[None],
                                channel, layout)
    codes, _ = _quantised(held[None], channel, layout, step)
    return [TrackData(int(n), channel, int(k), DELTA1, int(e), np.zeros(1, np.int64),
                      codes[:, i, :3 + (channel == ROTATION and k == FOUR)])
            if ok else TrackData(int(n), channel, FOUR if channel == ROTATION else 0, RAW, 0,
                                 np.zeros(1, np.int64), held[i:i + 1].astype(np.float32))
            for i, (n, k, e, ok) in enumerate(zip(nodes, layout, step, good, strict=True))]


def _quantised_tracks(channel: int, nodes: np.ndarray, values: np.ndarray,
                      tolerance: np.ndarray) -> list[TrackData]:
    """Quantised tracks, each at every frame or at selected keys, whichever is cheaper."""
    rotation = channel == ROTATION
    frames = values.shape[0]
    layout = layouts(values) if rotation else np.zeros(len(nodes), np.int64)
    width = np.where(layout == FOUR, 4, 3)
    step, good = coarsest_steps(values, tolerance, channel, layout)
    codes, decoded = _quantised(values, channel, layout, step)
    codes = np.swapaxes(codes, 0, 1)  # (n, F, w)
    bits, order = delta_cost(codes)
    out = []
    worth = _worth_keying(decoded, values, tolerance, rotation)
    keyed = {}
    if np.any(worth & good):
        rows = np.flatnonzero(worth & good)
        k_step, k_good = coarsest_steps(values[:, rows], _KEYED_SHARE * tolerance[:, rows],
                                        channel, layout[rows])
        k_codes, k_decoded = _quantised(values[:, rows], channel, layout[rows], k_step)
        for j, i in enumerate(rows):
            if not k_good[j]:
                continue
            kept = select(k_decoded[:, j], values[:, i], tolerance[:, i], rotation)
            track_codes = k_codes[kept, j, :width[i]]
            cost, k_order = delta_cost(track_codes[None])
            if cost[0] + frames < bits[i]:
                keyed[i] = (kept, track_codes, int(k_order[0]), int(k_step[j]))
    for i, node in enumerate(nodes):
        w = int(width[i])
        if i in keyed:
            kept, track_codes, k_order, k_step_i = keyed[i]
            out.append(TrackData(int(node), channel, int(layout[i]), k_order, k_step_i, kept,
                                 track_codes))
        elif good[i]:
            out.append(TrackData(int(node), channel, int(layout[i]), int(order[i]),
                                 int(step[i]), np.arange(frames), codes[i, :, :w]))
        else:  # no grid keeps the tolerance: float32 values at every frame
            out += _float_tracks(channel, nodes[i:i + 1], values[:, i:i + 1],
                                 tolerance[:, i:i + 1])
    return out


def _worth_keying(decoded: np.ndarray, values: np.ndarray, tolerance: np.ndarray,
                  rotation: bool) -> np.ndarray:
    """Per track, whether enough frames lie within tolerance of the midpoint of their
    neighbours for key removal to pay (a cheap first test of ``keys.reaches``)."""
    if len(values) < 3:
        return np.zeros(values.shape[1], bool)
    middle = interpolate(decoded[:-2], decoded[2:], np.float32(0.5), rotation=rotation)
    close = value_errors(middle, values[1:-1], rotation) <= tolerance[1:-1]
    return close.mean(axis=0) >= _KEYED_WORTH


def _float_tracks(channel: int, nodes: np.ndarray, values: np.ndarray,
                  tolerance: np.ndarray) -> list[TrackData]:
    """Float32 tracks (``--no-quantise``, or no grid is fine enough): every frame, or the keys
    within tolerance when that is cheaper (a key set costs a bit per frame)."""
    rotation = channel == ROTATION
    frames = values.shape[0]
    stored = values.astype(np.float32)
    width = 4 if rotation else 3
    out = []
    for i, node in enumerate(nodes):
        kept = select(stored[:, i], values[:, i], tolerance[:, i], rotation)
        if len(kept) * width * 32 + frames >= frames * width * 32:
            kept = np.arange(frames)
        out.append(TrackData(int(node), channel, FOUR if rotation else 0, RAW, 0, kept,
                             stored[kept, i]))
    return out
