"""The reducer's error measure, the one ACL uses: every node carries three virtual vertices on
its local axes, ``shell`` (3 cm) from the node in model space at rest; a frame's error at a node
is the largest model-space displacement of its vertices against the raw clip.

``Reference`` holds the raw clip's vertices and measures a reduced clip as the runtime decodes
and samples it (``DecodedClip``); ``sensitivities`` bounds how far a unit of value error in one
track can move any vertex of the track's subtree (what the error budget is split in).
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import ROTATION, SCALE, TRANSLATION, Clip, Nodes
from sinewy.core.math import trs_compose, world_matrices
from sinewy.core.tracks import DecodedClip

SHELL_DISTANCE_M = 0.03
_CELLS = 1 << 16  # (frame, node) or (frame, node pair) matrices per batch: 8 MB of float64

Channels = tuple[np.ndarray, np.ndarray, np.ndarray]  # local T (F, N, 3), R (F, N, 4), S (F, N, 3)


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


def virtual_vertices(nodes: Nodes, shell: float = SHELL_DISTANCE_M) -> np.ndarray:
    """Per node, the local distances ``(N, 3)`` of its three virtual vertices along its x, y and
    z axes: each lies ``shell`` from the node in model space at rest (an axis of zero scale
    keeps the unscaled distance)."""
    rest = model_matrices(compose(nodes.translation, nodes.rotation, nodes.scale), nodes)
    axis_scale = np.linalg.norm(rest[:, :3, :3], axis=1)  # (N, 3): length of each mapped axis
    return shell / np.where(axis_scale > 1e-8, axis_scale, 1.0)


def points(matrices: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """The virtual vertices (local distances ``(N, 3)``) through matrices ``(F, N, 4, 4)``:
    positions ``(F, N, 3, 3)`` (vertex, xyz)."""
    return (np.swapaxes(matrices[..., :3, :3], -1, -2) * vertices[..., None]
            + matrices[..., None, :3, 3])


def frame_chunks(frames: int, per_frame: int) -> list[slice]:
    """Slices of frames holding at most ``_CELLS`` matrices of ``per_frame`` each."""
    step = max(1, _CELLS // max(1, per_frame))
    return [slice(lo, min(lo + step, frames)) for lo in range(0, frames, step)]


class Reference:
    """The raw clip: its local channels and its virtual vertices in model space."""

    def __init__(self, channels: Channels, nodes: Nodes, shell: float) -> None:
        self.channels = channels
        self.nodes = nodes
        self.frames = channels[ROTATION].shape[0]
        self.vertices = virtual_vertices(nodes, shell)
        self.points = np.empty((self.frames, len(nodes), 3, 3))
        for part in frame_chunks(self.frames, len(nodes)):
            self.points[part] = self._points(*(c[part] for c in channels))

    def _points(self, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
        return points(model_matrices(compose(t, r, s), self.nodes), self.vertices)

    def node_errors(self, clip: Clip) -> np.ndarray:
        """Per node, the largest error (m) over every frame of ``clip`` as the runtime decodes
        and samples it."""
        decoded = DecodedClip.from_clip(clip)
        n = len(self.nodes)
        worst = np.zeros(n)
        for part in frame_chunks(self.frames, n):
            got = self._points(*sample_frames(decoded, self.nodes, part))
            gap = np.einsum("fnai,fnai->fna", got - self.points[part], got - self.points[part])
            np.maximum(worst, np.sqrt(gap.max(axis=(0, 2), initial=0.0)), out=worst)
        return worst


def sample_frames(decoded: DecodedClip, nodes: Nodes, frames: slice) -> Channels:
    """Local TRS at integer ``frames`` of a decoded clip, through the runtime's seek and sample
    (the rest pose where a channel has no track)."""
    at = np.arange(frames.start, frames.stop, dtype=np.float64)[:, None]
    out = []
    for channel, rest in zip(decoded.channels, (nodes.translation, nodes.rotation, nodes.scale),
                             strict=True):
        values = np.repeat(np.asarray(rest, np.float32)[None], len(at), axis=0)
        if len(channel):
            values[:, channel.nodes] = channel.sample(channel.seek(at), at)
        out.append(values)
    return out[TRANSLATION], out[ROTATION], out[SCALE]


def sensitivities(reference: Reference) -> np.ndarray:
    """``(3, F, N)``: per channel, frame and node, at least the most a unit of value error (the
    Euclidean norm of the difference; rotations as quaternions on one hemisphere) can move a
    virtual vertex of the node's subtree, the rest of the hierarchy as in the raw clip.

    With ``P`` the parent's model matrix and ``u`` a subtree vertex in the node's local space, a
    vertex moves by ``P dT`` for a translation error, by ``P T (R' - R) S u`` for a rotation
    error (``|R' - R| <= 2 |q' - q|``) and by ``P T R (S' - S) u`` for a scale error. ``|P|`` is
    at most the product of the ancestors' largest scale components, and ``|u|`` at most the
    radius ``rho`` of the subtree: the node's own vertices, or for each child ``c`` its offset
    ``|T_c|`` plus ``|S_c| rho_c``."""
    nodes = reference.nodes
    parents = np.asarray(nodes.parents)
    t, _, s = reference.channels
    largest = np.abs(s).max(axis=2).astype(np.float64)  # (F, N): |S| of each node
    above = np.ones_like(largest)  # product of the ancestors' |S|
    for start, end in nodes.levels:
        rows = parents[start:end]
        if rows[0] >= 0:
            above[:, start:end] = above[:, rows] * largest[:, rows]
    offset = np.sqrt(np.einsum("fni,fni->fn", t, t, dtype=np.float64))
    radius = np.broadcast_to(reference.vertices.max(axis=1), largest.shape).copy()
    for start, end in nodes.levels[::-1]:
        rows = parents[start:end]
        if rows[0] >= 0:
            reach = offset[:, start:end] + largest[:, start:end] * radius[:, start:end]
            np.maximum.at(radius, (slice(None), rows), reach)
    return np.stack([above, 2.0 * above * largest * radius, above * radius])
