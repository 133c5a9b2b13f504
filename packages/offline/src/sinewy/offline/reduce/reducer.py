"""``reduce_clip``: a dense baked ``RawClip`` to the tracks of a ``Clip`` within a model-space
error bound, in a few vectorised rounds.

1. The bound is split between the tracks (``budget.allocate``) by the rigorous linear bound of
   ``measure.sensitivities``; tracks that barely move are dropped or held first, their error
   set aside on every path through them.
2. Every channel is fitted to its per-frame tolerances at once (``fit.fit_channel``), the clip
   built and measured exactly as the runtime decodes and samples it, at every frame, over every
   node's virtual vertices (``measure.Reference``).
3. The budgets are scaled by the slack each subtree shows (``budget.refine``) and the clip
   fitted again (``ROUNDS`` rounds); the smallest clip within the bound wins. Should no round
   keep the bound (only float effects could make the linear bound fail), the budgets are
   halved, with the lossless clip as the last resort.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from sinewy.core.assets import ROTATION, Clip, Nodes
from sinewy.core.assets.clipcodec import TrackData
from sinewy.core.assets.layout import MAX_FRAMES
from sinewy.offline.scene import RawClip

from . import budget
from .build import build_clip, clip_report, lossless_tracks, rest_values
from .fit import fit_channel, held_values
from .keys import value_errors
from .measure import SHELL_DISTANCE_M, Channels, Reference, sensitivities

#: Fit-and-measure rounds of budget refinement; short clips (at most ``SHORT`` node-frames)
#: cost little and get ``SHORT_ROUNDS``.
ROUNDS, SHORT, SHORT_ROUNDS = 3, 1 << 14, 5
#: Halvings of the budget tried when no round keeps the bound, before the lossless clip.
FALLBACKS = 3
#: Node-frames (frames times nodes, all clips of a file together) past which a lossy reduction
#: is refused: about a minute of reduction here.
WORK_LIMIT = 1 << 23
#: A track whose rest pose (or one held value) is this close, as a share of the bound, is
#: dropped (held) before the bound is split, its error set aside.
_STILL, _HELD = 0.02, 0.01
#: What a held track may err by on top, as a share of the bound: its value's grid.
_HELD_GRID = 0.001


def reduce_clip(raw: RawClip, nodes: Nodes, *, max_error_mm: float = 0.1, quantise: bool = True,
                shell_distance_mm: float = SHELL_DISTANCE_M * 1000) -> tuple[Clip, dict[str, Any]]:
    """Reduce one baked clip to format tracks within ``max_error_mm`` (model space, virtual
    vertices ``shell_distance_mm`` from each node); returns the ``Clip`` and its report figures.

    ``max_error_mm=0`` keeps every key as float32; ``quantise=False`` keeps float32 values
    (keys are still removed)."""
    if not (np.isfinite(max_error_mm) and max_error_mm >= 0):
        raise ValueError(f"max_error_mm {max_error_mm}: expected a distance in mm >= 0")
    if not (np.isfinite(shell_distance_mm) and shell_distance_mm > 0):
        raise ValueError(f"shell_distance_mm {shell_distance_mm}: expected a distance > 0")
    channels = raw_channels(raw, nodes)
    reference = Reference(channels, nodes, shell_distance_mm / 1000.0)
    bound = max_error_mm / 1000.0
    if bound == 0:
        clip = build_clip(raw, lossless_tracks(channels, nodes))
        error = float(reference.node_errors(clip).max(initial=0.0))
        return clip, clip_report(raw, clip, nodes, error, {"rounds": 0, "fallback": None})
    plan = _Plan(reference, bound)
    best, fallback = plan.refined(raw, quantise), None
    for halving in range(1, FALLBACKS + 1):
        if best is not None:
            break
        best = plan.passing(plan.attempt(raw, np.full((len(nodes), 3), 0.5 ** halving),
                                         quantise))
        fallback = f"budget / {2 ** halving}"
    if best is None:
        clip = build_clip(raw, lossless_tracks(channels, nodes))
        best, fallback = _Result(clip, [], reference.node_errors(clip)), "lossless"
    error = float(best.errors.max(initial=0.0))
    return best.clip, clip_report(raw, best.clip, nodes, error,
                                  {"rounds": plan.rounds, "fallback": fallback})


def check_work(clips: list[RawClip], nodes: Nodes, max_error_mm: float) -> None:
    """Refuse, before any work, to reduce more than ``WORK_LIMIT`` node-frames (frames times
    nodes, over all clips of a file): the reduction's time and memory are linear in them."""
    total = sum(int(np.shape(c.rotation)[0]) for c in clips) * len(nodes)
    if max_error_mm > 0 and total > WORK_LIMIT:
        raise ValueError(f"{len(clips)} clips of {total // max(1, len(nodes))} frames in all on "
                         f"{len(nodes)} nodes are {total} node-frames, past the reduction "
                         f"budget of {WORK_LIMIT} per file (convert with --max-error 0 to keep "
                         "every key, or split the animation)")


def raw_channels(raw: RawClip, nodes: Nodes) -> Channels:
    """The clip's local T, R, S as float32 ``(F, N, 3|4|3)``, checked, rotations normalised
    where float32 rounding cannot explain their length."""
    n = len(nodes)
    arrays = []
    for name, width in (("translation", 3), ("rotation", 4), ("scale", 3)):
        a = np.asarray(getattr(raw, name), dtype=np.float32)
        if a.ndim != 3 or a.shape[1:] != (n, width) or a.shape[0] < 1:
            raise ValueError(f"clip {raw.name!r}: {name} has shape {a.shape}, expected "
                             f"(frames >= 1, {n}, {width})")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"clip {raw.name!r}: {name} holds non-finite values")
        arrays.append(a)
    t, r, s = arrays
    if not t.shape[0] == r.shape[0] == s.shape[0]:
        raise ValueError(f"clip {raw.name!r}: frame counts differ between channels")
    if r.shape[0] > MAX_FRAMES:
        raise ValueError(f"clip {raw.name!r}: {r.shape[0]} frames; a clip holds at most "
                         f"{MAX_FRAMES}")
    norm = np.linalg.norm(r, axis=-1, keepdims=True)
    if np.any(norm < 1e-6):
        raise ValueError(f"clip {raw.name!r}: rotation holds zero-length quaternions")
    off = np.abs(norm - 1.0) > 1e-6
    return t, np.where(off, r / norm, r).astype(np.float32), s


class _Plan:
    """The budget split of one clip: sensitivities, which tracks are still, and the rounds."""

    def __init__(self, reference: Reference, bound: float) -> None:
        nodes = reference.nodes
        self.reference = reference
        self.bound = bound
        self.parents = np.asarray(nodes.parents)
        self.sensitivity = sensitivities(reference)  # (3, F, N)
        self.values = [np.asarray(c, dtype=np.float64) for c in reference.channels]
        self.rest = rest_values(nodes)
        n = len(nodes)
        self.weights = np.zeros((n, 3))
        self.still = np.zeros((n, 3))  # the budget of a track dropped or held in advance
        for channel, (values, rest) in enumerate(zip(self.values, self.rest, strict=True)):
            rotation = channel == ROTATION
            gain = self.sensitivity[channel]
            to_rest = (gain * value_errors(values, rest[None], rotation)).max(axis=0)
            held = held_values(values, rotation)
            to_held = (gain * value_errors(values, held[None], rotation)).max(axis=0)
            dropped = to_rest <= _STILL * bound
            kept = ~dropped & (to_held <= _HELD * bound)
            self.still[:, channel] = np.where(dropped, to_rest * 1.001, np.where(
                kept, 2.001 * to_held + _HELD_GRID * bound, 0.0))
            self.weights[:, channel] = ~(dropped | kept)
        self.reserved = self.still.sum(axis=1)
        self.rounds = 0

    def attempt(self, raw: RawClip, scale: np.ndarray, quantise: bool) -> _Result:
        """Fit every channel to budgets scaled by ``scale``: the clip, its tracks and its
        per-node error."""
        budgets = budget.allocate(self.parents, self.weights, self.bound, self.reserved)
        budgets = budgets * scale + self.still
        all_nodes = np.arange(len(self.parents))
        tracks = []
        for channel, (values, rest) in enumerate(zip(self.values, self.rest, strict=True)):
            gain = self.sensitivity[channel]
            with np.errstate(divide="ignore"):
                tolerance = np.where(gain > 0, budgets[:, channel] / gain, np.inf)
            tracks += fit_channel(channel, all_nodes, values, rest, tolerance, quantise)
        return self.measured(raw, tracks)

    def measured(self, raw: RawClip, tracks: list[TrackData]) -> _Result:
        """The clip of ``tracks`` with its exact per-node error."""
        self.rounds += 1
        clip = build_clip(raw, tracks)
        return _Result(clip, tracks, self.reference.node_errors(clip))

    def passing(self, result: _Result) -> _Result | None:
        """``result`` when it keeps the bound."""
        return result if result.errors.max(initial=0.0) <= self.bound else None

    def refined(self, raw: RawClip, quantise: bool) -> _Result | None:
        """The smallest clip within the bound over ``ROUNDS`` rounds of budget refinement. A
        round that breaks the bound somewhere keeps, on every path to a node it broke, the
        tracks of the best clip so far (those nodes' errors are then that clip's)."""
        scale = np.ones((len(self.parents), 3))
        best, history = None, []
        short = self.sensitivity[0].size <= SHORT
        for _ in range(SHORT_ROUNDS if short else ROUNDS):
            result = self.attempt(raw, scale, quantise)
            history.append((scale, result.errors))
            scale = budget.refine(history, self.parents, self.bound)
            if best is not None and self.passing(result) is None:
                result = self.measured(raw, _mixed(result, best, self.parents, self.bound))
            if self.passing(result) and (best is None
                                         or result.clip.stored_bytes < best.clip.stored_bytes):
                best = result
        return best


class _Result(NamedTuple):
    clip: Clip
    tracks: list[TrackData]
    errors: np.ndarray  # (N,) largest error at each node over every frame


def _mixed(result: _Result, best: _Result, parents: np.ndarray, bound: float
           ) -> list[TrackData]:
    """The tracks of ``result``, but those of ``best`` on the paths to the nodes where
    ``result`` breaks the bound."""
    on_path = np.zeros(len(parents), bool)
    for node in np.flatnonzero(result.errors > bound):
        while node >= 0 and not on_path[node]:
            on_path[node] = True
            node = parents[node]
    return ([t for t in result.tracks if not on_path[t.node]]
            + [t for t in best.tracks if on_path[t.node]])
