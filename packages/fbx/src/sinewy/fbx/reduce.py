"""Clip key reduction and quantisation: a dense baked ``RawClip`` -> the tracks of a ``Clip``.

Error metric (the one ACL uses): every node carries three virtual vertices on its local axes,
placed so that they sit ``shell_distance`` (3 cm) from the node in model space at rest; the error
of a frame is the largest model-space displacement of any virtual vertex between the raw clip and
the reduced one. Model space accumulates error down the hierarchy, so both passes check every
move exactly in model space over the moved node's whole subtree:

1. Top-down, one channel (rotation, translation, scale) at a time, with the already reduced
   ancestors, against a cumulative budget: after the ``k``-th lossy channel step on the path from
   a root to node ``j``, ``j``'s vertices may be off by ``bound * k / n_j`` (``n_j`` lossy steps
   on that path), so the error reaches ``bound`` only once ``j`` itself is done. Each channel
   tries the rest pose (track dropped), one constant key, then greedy longest segments
   (lerp/slerp between keys), values quantised as the format defines, float keys for a track
   whose quantised keys break the budget.
2. Global refinement at the full bound, using the slack the even split leaves: drop tracks within
   the bound of the rest pose, hold near-constant ones, quantise float tracks, then remove keys
   cheapest first (a lazy heap of the error each removal would cause).

Rotation codes are the format's (``quantise_rotations``) moved to whichever neighbouring code
decodes closest. The built clip is decoded and measured at every frame; were the bound ever
passed (float differences), the clip is redone with half the budget, lossless as a last resort.

``max_error_mm=0`` is lossless: every key of every animated channel kept as float32, only exactly
constant channels shortened to one key and exact rest-pose channels dropped.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from sinewy.core.assets import (
    ROTATION,
    SCALE,
    TRANSLATION,
    Clip,
    Nodes,
    dequantise_rotations,
    dequantise_vectors,
    quantise_rotations,
    quantise_vectors,
)
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.tracks import interpolate, sample_track
from sinewy.fbx.scene import RawClip

SHELL_DISTANCE_M = 0.03
# Headroom for float differences between this check and a runtime sampler (0.5 % of the bound).
_MARGIN = 0.995
_ORDER = (ROTATION, TRANSLATION, SCALE)  # rotation first: it moves descendants the most
# At most this many (frame, subtree node) matrices in one batched evaluation (8 MB of float64).
_BATCH_CELLS = 65536
_NEIGHBOURS = np.array(list(itertools.product((-1, 0, 1), repeat=3)))  # code steps (27, 3)


@dataclass
class _Track:
    node: int
    channel: int
    frames: np.ndarray  # int64 (n,) key frame numbers
    values: np.ndarray  # float32 (n, w) the values a sampler decodes
    codes: np.ndarray | None  # uint16 (n, w) when quantised
    value_range: np.ndarray  # float32 (6,): min xyz, extent xyz of quantised T/S

    @property
    def quantised(self) -> bool:
        return self.codes is not None


def _quantise_rotations(quats: np.ndarray) -> np.ndarray:
    """The format's rotation codes, each moved to whichever of its 27 neighbours (+-1 per kept
    component) decodes closest to the quaternion (the first such, the code itself on a tie)."""
    quats = np.asarray(quats, dtype=np.float64).reshape(-1, 4)
    codes = quantise_rotations(quats)
    quats = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    candidates = np.repeat(codes[None].astype(np.int64), 1 + len(_NEIGHBOURS), axis=0)
    candidates[1:, :, :3] = np.clip(candidates[1:, :, :3] + _NEIGHBOURS[:, None, :], 0, 65535)
    decoded = dequantise_rotations(candidates.reshape(-1, 4).astype(np.uint16))
    decoded = decoded.astype(np.float64).reshape(candidates.shape)
    decoded /= np.linalg.norm(decoded, axis=-1, keepdims=True)
    closeness = np.abs(np.sum(decoded * quats, axis=-1))  # (28, n)
    best = np.argmax(closeness, axis=0)
    return candidates[best, np.arange(len(quats))].astype(np.uint16)


# ----------------------------------------------------------------------------- model space

def compose(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Local matrices ``T @ R @ S`` (float64 ``(..., 4, 4)``) from TRS arrays (xyzw rotations).

    Rotations count as normalised: float32 storage leaves ``|q|`` off 1 by ~1e-7, and
    ``quat_to_mat`` of a non-unit q is ``|q|^2`` times its rotation, so the scale is divided by
    ``|q|^2`` (a cheap exact normalisation)."""
    q = np.asarray(rotation, dtype=np.float64)
    return trs_compose(translation, q, scale / np.einsum("...i,...i->...", q, q)[..., None])


def model_matrices(local: np.ndarray, nodes: Nodes) -> np.ndarray:
    """Model-space float64 matrices ``(..., N, 4, 4)`` from local ones, by depth level."""
    return world_matrices(np.asarray(local, dtype=np.float64), nodes.parents, nodes.levels)


def virtual_vertices(nodes: Nodes, shell_distance: float = SHELL_DISTANCE_M) -> np.ndarray:
    """Per node, three points ``(N, 3, 3)`` in its local space on its x, y, z axes, scaled so that
    each lies ``shell_distance`` from the node in model space at rest (zero scale keeps the
    unscaled distance)."""
    rest = model_matrices(compose(nodes.translation, nodes.rotation, nodes.scale), nodes)
    axis_scale = np.linalg.norm(rest[:, :3, :3], axis=1)  # (N, 3): length of each mapped axis
    axis_scale = np.where(axis_scale > 1e-8, axis_scale, 1.0)
    return np.eye(3)[None, :, :] * (shell_distance / axis_scale)[:, :, None]


def _points(world: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Virtual vertices ``(N, 3, 3)`` through matrices ``(F, N, 4, 4)`` -> ``(F, N, 3, 3)``."""
    return (np.einsum("fnij,naj->fnai", world[..., :3, :3], vertices)
            + world[..., None, :3, 3])


def model_space_error(
    nodes: Nodes,
    reference: tuple[np.ndarray, np.ndarray, np.ndarray],
    test: tuple[np.ndarray, np.ndarray, np.ndarray],
    *,
    shell_distance: float = SHELL_DISTANCE_M,
) -> np.ndarray:
    """Per frame and node, the largest displacement (metres, ``(F, N)``) of the node's virtual
    vertices in model space between two poses given as local (translation, rotation, scale)
    arrays of shape ``(F, N, 3|4|3)``."""
    vertices = virtual_vertices(nodes, shell_distance)
    ref = _points(model_matrices(compose(*reference), nodes), vertices)
    got = _points(model_matrices(compose(*test), nodes), vertices)
    return np.sqrt(np.max(np.sum((ref - got) ** 2, axis=-1), axis=-1))


# ----------------------------------------------------------------------------- the reducer

def reduce_clip(
    raw: RawClip,
    nodes: Nodes,
    *,
    max_error_mm: float = 0.1,
    quantise: bool = True,
    shell_distance_mm: float = SHELL_DISTANCE_M * 1000,
) -> tuple[Clip, dict[str, Any]]:
    """Reduce one baked clip to format tracks within ``max_error_mm`` (model space, virtual
    vertices ``shell_distance_mm`` from each node); returns the ``Clip`` and its report figures.

    ``max_error_mm=0`` keeps every key as float32 (``quantise`` is then ignored)."""
    if not (np.isfinite(max_error_mm) and max_error_mm >= 0):
        raise ValueError(f"max_error_mm {max_error_mm}: expected a distance in mm >= 0")
    if not (np.isfinite(shell_distance_mm) and shell_distance_mm > 0):
        raise ValueError(f"shell_distance_mm {shell_distance_mm}: expected a distance > 0")
    translation, rotation, scale = _raw_channels(raw, nodes)
    frame_count = rotation.shape[0]
    if frame_count > 65536:
        raise ValueError(f"clip {raw.name!r}: {frame_count} frames; key frames are uint16 "
                         "(at most 65536 frames)")
    channels = {TRANSLATION: translation, ROTATION: rotation, SCALE: scale}
    shell = shell_distance_mm / 1000.0
    bound = max_error_mm / 1000.0

    def built(tracks: list[_Track]) -> tuple[list[_Track], Clip, float]:
        clip = _build_clip(raw, tracks)
        return tracks, clip, _max_error(clip, channels, nodes, shell)

    if bound <= 0:
        tracks, clip, error = built(_lossless_tracks(channels, nodes))
    else:
        budget = bound
        for _ in range(4):  # halve the budget should float differences ever break the bound
            tracks = _lossy_tracks(channels, nodes, budget * _MARGIN, quantise, shell)
            tracks, clip, error = built(
                _Refiner(tracks, channels, nodes, budget * _MARGIN, shell).run(quantise))
            if error <= bound:
                break
            budget *= 0.5
        else:
            tracks, clip, error = built(_lossless_tracks(channels, nodes))
    return clip, _report(raw, clip, tracks, channels, nodes, error)


def _raw_channels(raw: RawClip, nodes: Nodes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = len(nodes)
    shapes = {"translation": 3, "rotation": 4, "scale": 3}
    arrays = []
    for name, width in shapes.items():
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
    norm = np.linalg.norm(r, axis=-1, keepdims=True)
    if np.any(norm < 1e-6):
        raise ValueError(f"clip {raw.name!r}: rotation holds zero-length quaternions")
    off = np.abs(norm - 1.0) > 1e-6  # renormalise only what float32 rounding cannot explain
    return t, np.where(off, r / norm, r).astype(np.float32), s


def _rest_value(nodes: Nodes, channel: int, node: int) -> np.ndarray:
    rest = {TRANSLATION: nodes.translation, ROTATION: nodes.rotation, SCALE: nodes.scale}
    return np.asarray(rest[channel][node], dtype=np.float32)


def _kind(values: np.ndarray, rest: np.ndarray, channel: int) -> str:
    """'rest' (exactly the rest pose), 'constant' (exactly one value) or 'animated'."""
    if np.all(values == rest) or (channel == ROTATION and np.all(values == -rest)):
        return "rest"
    if np.all(values == values[0]):
        return "constant"
    return "animated"


def _constant_track(node: int, channel: int, value: np.ndarray, quantised: bool) -> _Track:
    value = np.asarray(value, dtype=np.float32)[None, :]
    frames = np.zeros(1, dtype=np.int64)
    if quantised and channel != ROTATION:  # extent 0 stores the value exactly in the range
        codes, value_range = quantise_vectors(value)
        return _Track(node, channel, frames, value, codes, value_range)
    return _Track(node, channel, frames, value, None, np.zeros(6, np.float32))


def _lossless_tracks(channels: dict[int, np.ndarray], nodes: Nodes) -> list[_Track]:
    frame_count = channels[ROTATION].shape[0]
    all_frames = np.arange(frame_count, dtype=np.int64)
    tracks = []
    for node in range(len(nodes)):
        for channel in (TRANSLATION, ROTATION, SCALE):
            values = channels[channel][:, node]
            kind = _kind(values, _rest_value(nodes, channel, node), channel)
            if kind == "constant":
                tracks.append(_constant_track(node, channel, values[0], quantised=False))
            elif kind == "animated":
                tracks.append(_Track(node, channel, all_frames, values.copy(), None,
                                     np.zeros(6, np.float32)))
    return tracks


class _NodeCheck:
    """Exact model-space check of one node's candidate channel values over its subtree."""

    def __init__(self, parent_world: np.ndarray, local_points: np.ndarray, targets: np.ndarray,
                 current: dict[int, np.ndarray]) -> None:
        self.parent_world = parent_world  # (F, 4, 4) reduced parent, model space
        self.local_points = local_points  # (F, M, 3) subtree virtual vertices in this node's space
        self.targets = targets  # (F, M, 3) raw model-space positions
        self.current = current  # channel -> (F, w) values decided so far (raw where undecided)
        self.allowance_sq: np.ndarray = np.zeros(0)  # (M,)

    def frames_ok(self, frames: np.ndarray | slice, channel: int, values: np.ndarray
                  ) -> np.ndarray:
        """Per frame, whether every subtree vertex stays within its allowance were the channel
        ``values`` at ``frames``."""
        parts = [values if c == channel else self.current[c][frames]
                 for c in (TRANSLATION, ROTATION, SCALE)]
        m = self.parent_world[frames] @ compose(*parts)
        pos = self.local_points[frames] @ np.swapaxes(m[:, :3, :3], -1, -2) + m[:, None, :3, 3]
        pos -= self.targets[frames]
        return np.all(np.einsum("fmi,fmi->fm", pos, pos) <= self.allowance_sq, axis=1)

    def ok(self, frames: np.ndarray | slice, channel: int, values: np.ndarray) -> bool:
        """Whether the channel ``values`` at ``frames`` keep the whole subtree in budget."""
        return bool(self.frames_ok(frames, channel, values).all())


def _lossy_tracks(channels: dict[int, np.ndarray], nodes: Nodes, bound: float, quantise: bool,
                  shell: float) -> list[_Track]:
    parents = np.asarray(nodes.parents)
    n = len(nodes)
    frame_count = channels[ROTATION].shape[0]
    local_raw = compose(channels[TRANSLATION], channels[ROTATION], channels[SCALE])
    vertices = virtual_vertices(nodes, shell)
    targets_all = _points(model_matrices(local_raw, nodes), vertices)  # (F, N, 3, 3)

    kinds = {(i, c): _kind(channels[c][:, i], _rest_value(nodes, c, i), c)
             for i in range(n) for c in _ORDER}
    steps = np.array([sum(kinds[i, c] == "animated" for c in _ORDER) for i in range(n)])
    cumulative = steps.copy()
    subtrees: list[list[int]] = [[i] for i in range(n)]
    for i in range(n):
        if parents[i] >= 0:
            cumulative[i] += cumulative[parents[i]]
    for i in range(n - 1, -1, -1):  # children after parents: collect subtrees bottom-up
        if parents[i] >= 0:
            subtrees[parents[i]].extend(subtrees[i])

    identity = np.broadcast_to(np.eye(4), (frame_count, 4, 4))
    world_lossy = np.empty_like(local_raw)
    tracks: list[_Track] = []
    for i in range(n):
        p = parents[i]
        parent_world = world_lossy[:, p] if p >= 0 else identity
        current = {c: channels[c][:, i] for c in _ORDER}
        for c in _ORDER:
            if kinds[i, c] == "constant":
                tracks.append(_constant_track(i, c, current[c][0], quantise))
        if steps[i]:
            sub = sorted(subtrees[i])
            check = _NodeCheck(parent_world, _subtree_points(local_raw, parents, sub, vertices),
                               targets_all[:, sub].reshape(frame_count, -1, 3), current)
            done = cumulative[p] if p >= 0 else 0
            denominators = np.repeat(cumulative[sub], 3)
            for c in _ORDER:
                if kinds[i, c] != "animated":
                    continue
                done += 1
                check.allowance_sq = (bound * done / denominators) ** 2
                track, decoded = _fit_channel(i, c, channels[c][:, i],
                                              _rest_value(nodes, c, i), check, quantise)
                current[c] = decoded
                if track is not None:
                    tracks.append(track)
        world_lossy[:, i] = parent_world @ compose(
            current[TRANSLATION], current[ROTATION], current[SCALE])
    tracks.sort(key=lambda tr: (tr.node, tr.channel))
    return tracks


def _subtree_points(local_raw: np.ndarray, parents: np.ndarray, sub: list[int],
                    vertices: np.ndarray) -> np.ndarray:
    """Virtual vertices of the subtree ``sub`` (root first, depth order) in the root's local
    space at every raw frame: ``(F, 3 * len(sub), 3)``."""
    frame_count = local_raw.shape[0]
    position = {j: k for k, j in enumerate(sub)}
    relative = np.empty((frame_count, len(sub), 4, 4))
    relative[:, 0] = np.eye(4)
    for k, j in enumerate(sub[1:], start=1):
        relative[:, k] = relative[:, position[parents[j]]] @ local_raw[:, j]
    return _points(relative, vertices[sub]).reshape(frame_count, -1, 3)


def _fit_channel(node: int, channel: int, raw: np.ndarray, rest: np.ndarray, check: _NodeCheck,
                 quantise: bool) -> tuple[_Track | None, np.ndarray]:
    """The cheapest track for one channel within the check's budget, and its decoded values."""
    frame_count = len(raw)
    everywhere = slice(None)
    rotation = channel == ROTATION
    held = np.broadcast_to(rest, raw.shape)
    if check.ok(everywhere, channel, held):
        return None, held
    for track in _constant_candidates(node, channel, raw, quantise):
        held = np.broadcast_to(track.values[0], raw.shape)
        if check.ok(everywhere, channel, held):
            return track, held
    for use_codes in ((True, False) if quantise else (False,)):
        codes, value_range = None, np.zeros(6, np.float32)
        values = raw
        if use_codes:
            if rotation:
                codes = _quantise_rotations(raw)
                values = dequantise_rotations(codes)
            else:
                codes, value_range = quantise_vectors(raw)
                values = dequantise_vectors(codes, value_range)
            if not check.ok(everywhere, channel, values):
                continue  # quantised keys alone break the budget: float keys for this track
        keys = _greedy_keys(values, channel, check)
        track = _Track(node, channel, keys, values[keys].copy(),
                       None if codes is None else codes[keys].copy(), value_range)
        decoded = sample_track(keys, track.values, np.arange(frame_count), rotation=rotation)
        return track, decoded
    raise AssertionError("float keys at every frame always meet the budget")


def _constant_candidates(node: int, channel: int, raw: np.ndarray, quantise: bool) -> list[_Track]:
    if channel == ROTATION:
        aligned = raw * np.where(raw @ raw[0] < 0, -1.0, 1.0)[:, None]
        mean = aligned.mean(axis=0)
        value = (mean / np.linalg.norm(mean)).astype(np.float32)
        candidates = [_constant_track(node, channel, value, False)]
        if quantise:
            codes = _quantise_rotations(value[None, :])
            candidates.insert(0, _Track(node, channel, np.zeros(1, np.int64),
                                        dequantise_rotations(codes), codes,
                                        np.zeros(6, np.float32)))
        return candidates
    value = (raw.min(axis=0) + raw.max(axis=0)) * 0.5
    return [_constant_track(node, channel, value, quantise)]


def _greedy_keys(values: np.ndarray, channel: int, check: _NodeCheck) -> np.ndarray:
    """Key frames: from each key, the farthest next key whose segment meets the budget."""
    last = len(values) - 1
    rotation = channel == ROTATION
    # Segments over one frame (a, a + 2), the ones densely keyed tracks try at every key, all
    # checked at once.
    halves = interpolate(values[:-2], values[2:], np.full(max(last - 1, 0), 0.5),
                         rotation=rotation)
    short = check.frames_ok(np.arange(1, last), channel, halves) if last >= 2 else None

    def segment_ok(a: int, b: int) -> bool:
        if b - a < 2:
            return True
        if b - a == 2:
            return bool(short[a])
        inner = np.arange(a + 1, b)
        t = (inner - a) / (b - a)
        between = interpolate(values[a], values[b], t, rotation=rotation)
        return check.ok(inner, channel, between)

    keys = [0]
    a, span = 0, 4
    while a < last:
        good, bad = a + 1, None
        b = min(a + span, last)
        while bad is None and good < last:
            if segment_ok(a, b):
                good = b
                b = min(a + 2 * (b - a), last)
            else:
                bad = b
        if bad is not None:
            while bad - good > 1:
                mid = (good + bad) // 2
                if segment_ok(a, mid):
                    good = mid
                else:
                    bad = mid
        keys.append(good)
        span, a = max(good - a, 2), good
    return np.asarray(keys, dtype=np.int64)


class _Refiner:
    """Global greedy refinement at the full bound, after the top-down pass has left slack: each
    move (quantise a float track, drop or hold a track, remove one key) is checked exactly on
    the moved node's subtree in model space, with every other track as currently reduced. Keys
    go cheapest first (a lazy heap of the error each removal would cause); a removal's error is
    evaluated again only once a commit has touched its node, an ancestor or its subtree."""

    def __init__(self, tracks: list[_Track], channels: dict[int, np.ndarray], nodes: Nodes,
                 bound: float, shell: float) -> None:
        self.tracks = tracks
        self.nodes = nodes
        self.bound_sq = bound * bound
        self.parents = np.asarray(nodes.parents)
        self.frame_count = channels[ROTATION].shape[0]
        self.raw = channels
        self.vertices = virtual_vertices(nodes, shell)
        local_raw = compose(channels[TRANSLATION], channels[ROTATION], channels[SCALE])
        self.targets = _points(model_matrices(local_raw, nodes), self.vertices)
        decoded = decode_tracks(tracks, nodes, self.frame_count)
        self.values = dict(zip((TRANSLATION, ROTATION, SCALE), decoded, strict=True))
        self.local = compose(*decoded)
        self.world = model_matrices(self.local, nodes)
        n = len(nodes)
        subtrees: list[list[int]] = [[i] for i in range(n)]
        for i in range(n - 1, -1, -1):
            if self.parents[i] >= 0:
                subtrees[self.parents[i]].extend(subtrees[i])
        self.subtrees = [np.array(sorted(sub)) for sub in subtrees]
        # per node: (row in the subtree, its node, its parent's row) below the subtree's root
        self.links = []
        for sub in self.subtrees:
            row = {int(j): k for k, j in enumerate(sub)}
            self.links.append([(k, int(j), row[int(self.parents[j])])
                               for k, j in enumerate(sub) if k])
        # a commit at node j changes what a try at any of its ancestors or its subtree computes
        self.affected = []
        for j in range(n):
            chain, p = [], int(self.parents[j])
            while p >= 0:
                chain.append(p)
                p = int(self.parents[p])
            self.affected.append(np.concatenate([chain, self.subtrees[j]]).astype(np.intp))
        self.commits = 0
        self.changed = np.zeros(n, dtype=np.int64)  # per node: the commit that last affected it

    def _errors(self, node: int, channel: int, frames: slice | np.ndarray, values: np.ndarray
                ) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Per frame of ``frames`` (a slice or frame numbers), the largest squared error on
        ``node``'s subtree were the channel set to ``values`` there; with what ``_commit``
        needs."""
        parts = [values if c == channel else self.values[c][frames, node]
                 for c in (TRANSLATION, ROTATION, SCALE)]
        local = compose(*parts)
        sub = self.subtrees[node]
        parent = self.parents[node]
        world = np.empty((len(local), len(sub), 4, 4))
        world[:, 0] = local if parent < 0 else self.world[frames, parent] @ local
        for k, j, above in self.links[node]:
            np.matmul(world[:, above], self.local[frames, j], out=world[:, k])
        points = _points(world, self.vertices[sub])
        points -= self.targets[frames][:, sub]
        errors = np.einsum("...i,...i->...", points, points).reshape(len(local), -1)
        return errors.max(axis=1, initial=0.0), (local, world)

    def _frame_errors(self, node: int, channel: int, frames: np.ndarray, values: np.ndarray
                      ) -> np.ndarray:
        """``_errors`` without the state, over any number of frames: in parts of at most
        ``_BATCH_CELLS`` (frame, subtree node) matrices, which bounds the memory."""
        step = max(1, _BATCH_CELLS // len(self.subtrees[node]))
        return np.concatenate([
            self._errors(node, channel, frames[lo:lo + step], values[lo:lo + step])[0]
            for lo in range(0, len(frames), step)])

    def _try(self, node: int, channel: int, frames: slice, values: np.ndarray
             ) -> tuple[float, tuple[np.ndarray, np.ndarray]]:
        """Largest squared error on ``node``'s subtree over ``frames`` were the channel set to
        ``values`` there; with what ``_commit`` needs."""
        errors, state = self._errors(node, channel, frames, values)
        return float(errors.max(initial=0.0)), state

    def _commit(self, node: int, channel: int, frames: slice, values: np.ndarray,
                state: tuple[np.ndarray, np.ndarray]) -> None:
        local, world = state
        self.values[channel][frames, node] = values
        self.local[frames, node] = local
        self.world[frames, self.subtrees[node]] = world
        self.commits += 1
        self.changed[self.affected[node]] = self.commits

    def run(self, quantise: bool) -> list[_Track]:
        """The refined tracks."""
        everywhere = slice(None)
        kept: list[_Track] = []
        for track in sorted(self.tracks, key=lambda t: -len(t.frames)):
            node, channel = track.node, track.channel
            rotation = channel == ROTATION
            rest = np.broadcast_to(_rest_value(self.nodes, channel, node),
                                   (self.frame_count, track.values.shape[1]))
            error, state = self._try(node, channel, everywhere, rest)
            if error <= self.bound_sq:
                self._commit(node, channel, everywhere, rest, state)
                continue
            if len(track.frames) > 1:
                raw = self.raw[channel][:, node]
                for held in _constant_candidates(node, channel, raw, quantise):
                    values = np.broadcast_to(held.values[0], raw.shape)
                    error, state = self._try(node, channel, everywhere, values)
                    if error <= self.bound_sq:
                        self._commit(node, channel, everywhere, values, state)
                        track = held
                        break
            if quantise and not track.quantised:
                candidate = _quantised(track)
                values = sample_track(candidate.frames, candidate.values,
                                      np.arange(self.frame_count), rotation=rotation)
                error, state = self._try(node, channel, everywhere, values)
                if error <= self.bound_sq:
                    self._commit(node, channel, everywhere, values, state)
                    track = candidate
            kept.append(track)
        return sorted(self._remove_keys(kept), key=lambda t: (t.node, t.channel))

    def _remove_keys(self, tracks: list[_Track]) -> list[_Track]:
        alive = [np.ones(len(t.frames), dtype=bool) for t in tracks]
        before = [np.arange(len(t.frames)) - 1 for t in tracks]
        after = [np.arange(len(t.frames)) + 1 for t in tracks]
        # per (track, key): (commit count, error, frames, values) of its removal, valid while
        # no commit has affected its node (its ancestors, itself or its subtree)
        evaluated: dict[tuple[int, int], tuple[int, float, slice, np.ndarray]] = {}

        def evaluate(ti: int, keys: np.ndarray) -> None:
            """Evaluate removing each of ``keys`` (interior, alive) of track ``ti``, in one
            batch: each interpolated between its neighbours over the frames between them."""
            t = tracks[ti]
            a, b = t.frames[before[ti][keys]], t.frames[after[ti][keys]]
            counts = b - a - 1  # >= 1: key frames are distinct integers
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
            inner = np.arange(counts.sum()) - np.repeat(starts - a - 1, counts)  # frame numbers
            weights = (inner - np.repeat(a, counts)) / np.repeat(b - a, counts)
            values = interpolate(t.values[np.repeat(before[ti][keys], counts)],
                                 t.values[np.repeat(after[ti][keys], counts)], weights,
                                 rotation=t.channel == ROTATION)
            errors = self._frame_errors(t.node, t.channel, inner, values)
            for m, lo, n, first, error in zip(keys.tolist(), starts.tolist(), counts.tolist(),
                                              a.tolist(), np.maximum.reduceat(errors, starts),
                                              strict=True):
                evaluated[ti, m] = (self.commits, float(error), slice(first + 1, first + 1 + n),
                                    values[lo:lo + n])

        heap = []
        for ti, t in enumerate(tracks):
            interior = np.arange(1, len(t.frames) - 1)
            if len(interior):
                evaluate(ti, interior)
                heap.extend((evaluated[ti, m][1], ti, m) for m in interior.tolist())
        heapq.heapify(heap)
        while heap:
            stale, ti, m = heapq.heappop(heap)
            if not alive[ti][m]:
                continue
            t = tracks[ti]
            if evaluated[ti, m][0] < self.changed[t.node]:
                evaluate(ti, np.array([m]))
            _, error, frames, values = evaluated[ti, m]
            if error > self.bound_sq:
                continue
            if error > stale and heap and error > heap[0][0]:
                heapq.heappush(heap, (error, ti, m))
                continue
            self._commit(t.node, t.channel, frames, values,
                         self._try(t.node, t.channel, frames, values)[1])
            alive[ti][m] = False
            del evaluated[ti, m]
            a, b = before[ti][m], after[ti][m]
            after[ti][a], before[ti][b] = b, a
            neighbours = [k for k in (a, b) if 0 < k < len(t.frames) - 1]
            if neighbours:
                evaluate(ti, np.array(neighbours))
                for k in neighbours:
                    heapq.heappush(heap, (evaluated[ti, k][1], ti, int(k)))
        out = []
        for ti, t in enumerate(tracks):
            keep = alive[ti]
            out.append(_Track(t.node, t.channel, t.frames[keep], t.values[keep],
                              None if t.codes is None else t.codes[keep], t.value_range))
        return out


def _quantised(track: _Track) -> _Track:
    """The same keys with quantised values."""
    if track.channel == ROTATION:
        codes = _quantise_rotations(track.values)
        return _Track(track.node, track.channel, track.frames, dequantise_rotations(codes),
                      codes, np.zeros(6, np.float32))
    codes, value_range = quantise_vectors(track.values)
    return _Track(track.node, track.channel, track.frames,
                  dequantise_vectors(codes, value_range), codes, value_range)


# ----------------------------------------------------------------------------- output

def decode_tracks(tracks_or_clip: Clip | list[_Track], nodes: Nodes,
                  frame_count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local (translation, rotation, scale) ``(F, N, ·)`` at every frame of a clip's tracks
    (the rest pose where a channel has no track)."""
    n = len(nodes)
    out = {TRANSLATION: np.broadcast_to(nodes.translation, (frame_count, n, 3)).copy(),
           ROTATION: np.broadcast_to(nodes.rotation, (frame_count, n, 4)).copy(),
           SCALE: np.broadcast_to(nodes.scale, (frame_count, n, 3)).copy()}
    at = np.arange(frame_count)
    if isinstance(tracks_or_clip, Clip):
        clip = tracks_or_clip
        items = []
        for k in range(clip.track_count):
            frames, values = clip.decode_track(k)
            items.append((int(clip.track_node[k]), int(clip.track_channel[k]), frames, values))
    else:
        items = [(t.node, t.channel, t.frames, t.values) for t in tracks_or_clip]
    for node, channel, frames, values in items:
        out[channel][:, node] = sample_track(frames, values, at, rotation=channel == ROTATION)
    return out[TRANSLATION], out[ROTATION], out[SCALE]


def _max_error(clip: Clip, channels: dict[int, np.ndarray], nodes: Nodes,
               shell: float) -> float:
    frame_count = channels[ROTATION].shape[0]
    reference = (channels[TRANSLATION], channels[ROTATION], channels[SCALE])
    decoded = decode_tracks(clip, nodes, frame_count)
    errors = model_space_error(nodes, reference, decoded, shell_distance=shell)
    return float(errors.max(initial=0.0))  # 0.0 for a scene without nodes


def _build_clip(raw: RawClip, tracks: list[_Track]) -> Clip:
    counts = np.array([len(t.frames) for t in tracks], dtype=np.int64)
    key_offset = np.zeros(len(tracks) + 1, dtype=np.uint32)
    key_offset[1:] = np.cumsum(counts)
    value_offset = np.zeros(len(tracks), dtype=np.uint32)
    float_pool: list[np.ndarray] = []
    quant_pool: list[np.ndarray] = []
    float_size = quant_size = 0
    for k, t in enumerate(tracks):
        if t.quantised:
            value_offset[k] = quant_size
            quant_pool.append(t.codes.reshape(-1))
            quant_size += t.codes.size
        else:
            value_offset[k] = float_size
            float_pool.append(t.values.reshape(-1))
            float_size += t.values.size

    def pool(parts: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)

    return Clip(
        name=raw.name,
        duration=float(raw.duration),
        sample_rate=float(raw.sample_rate),
        source_fps=float(raw.source_fps),
        start_time=float(raw.start_time),
        track_node=np.array([t.node for t in tracks], dtype=np.int32),
        track_channel=np.array([t.channel for t in tracks], dtype=np.uint8),
        track_quantised=np.array([t.quantised for t in tracks], dtype=bool),
        key_offset=key_offset,
        key_frames=(np.concatenate([t.frames for t in tracks]).astype(np.uint16)
                    if tracks else np.zeros(0, np.uint16)),
        value_offset=value_offset,
        float_values=pool(float_pool, np.float32),
        quant_values=pool(quant_pool, np.uint16),
        track_range=(np.stack([t.value_range for t in tracks]).astype(np.float32)
                     if tracks else np.zeros((0, 6), np.float32)),
    )


CLIP_ARRAYS = ("track_node", "track_channel", "track_quantised", "key_offset", "key_frames",
               "value_offset", "float_values", "quant_values", "track_range")


def clip_bytes(clip: Clip) -> int:
    """Bytes of a clip's track storage (every array of the contract)."""
    return int(sum(np.asarray(getattr(clip, name)).nbytes for name in CLIP_ARRAYS))


def _report(raw: RawClip, clip: Clip, tracks: list[_Track], channels: dict[int, np.ndarray],
            nodes: Nodes, error: float) -> dict[str, Any]:
    frame_count = channels[ROTATION].shape[0]
    n = len(nodes)
    multi = {(t.node, t.channel) for t in tracks if len(t.frames) > 1}
    rotation_only = sum(1 for i in range(n) if (i, ROTATION) in multi
                        and (i, TRANSLATION) not in multi and (i, SCALE) not in multi)
    return {
        "clip": raw.name,
        "frames": frame_count,
        "nodes": n,
        "tracks_in": 3 * n,
        "tracks_out": len(tracks),
        "dropped": 3 * n - len(tracks),
        "constant": sum(1 for t in tracks if len(t.frames) == 1),
        "rotation_only": rotation_only,
        "quantised": int(np.count_nonzero(clip.track_quantised)),
        "keys_in": 3 * n * frame_count,
        "keys_out": int(clip.key_offset[-1]),
        "bytes_raw": frame_count * n * 10 * 4,
        "bytes_stored": clip_bytes(clip),
        "max_error_mm": error * 1000.0,
    }
