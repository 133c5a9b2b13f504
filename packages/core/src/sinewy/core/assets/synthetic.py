"""A synthetic, valid asset of a chosen size (for tests, benchmarks and tools without FBX)."""

from __future__ import annotations

import numpy as np

from .clipcodec import RAW, TrackData, encode_tracks
from .model import ROTATION, SCALE, TRANSLATION, Asset, Clip, Mesh, Nodes, Skin
from .quantise import FOUR, quantise


def synthetic_asset(vertices: int = 2000, bones: int = 20, keys: int = 2000, *,
                    clips: int = 2, influences: int = 4, seed: int = 0) -> Asset:
    """A skinned mesh of about ``vertices`` vertices on a tree of ``bones`` bones (plus a root
    and a mesh node) and ``clips`` clips with about ``keys`` keys in all; the first clip's
    tracks are float, the others' quantised (every rotation, translation and scale channel of
    each bone animated, the keys spread over the tracks). With ``influences=8`` the skin has 8
    slots per vertex, every other vertex using only the first 4 (the rest weight 0, joint 0)."""
    rng = np.random.default_rng(seed)
    n = bones + 2  # root, mesh node, bones
    parents = np.empty(n, np.int32)
    parents[:2] = (-1, 0)
    parents[2] = 0
    parents[3:] = [rng.integers(2, i) for i in range(3, n)]
    order, parents = _depth_order(parents)
    names = [("root", "body")[i] if i < 2 else f"bone_{i - 2:03d}" for i in order]
    depth = _depths(parents)
    levels = np.array([[np.searchsorted(depth, d), np.searchsorted(depth, d, "right")]
                       for d in range(depth.max() + 1)], np.int32)
    rotation = _unit(rng.normal(size=(n, 4)))
    nodes = Nodes(names, parents, levels, rng.normal(size=(n, 3)).astype(np.float32),
                  rotation, np.ones((n, 3), np.float32), np.array([i >= 2 for i in order]))
    side = max(2, int(np.sqrt(vertices)))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)
    v = len(grid)
    quads = (np.arange(side - 1)[:, None] * side + np.arange(side - 1)).ravel()
    tris = np.stack([quads, quads + 1, quads + side, quads + 1, quads + side + 1, quads + side],
                    axis=1).ravel()
    positions = np.zeros((v, 3), np.float32)
    positions[:, :2] = grid / side
    normals = np.tile(np.float32([0, 0, 1]), (v, 1))
    half = len(tris) // 6 * 3
    mesh = Mesh("body", int(np.flatnonzero(order == 1)[0]), positions, normals,
                (grid / side).astype(np.float32), tris,
                np.array([[0, half, 0], [half, len(tris) - half, 1]], np.int32),
                ["skin", "cloth"], rng.permutation(np.repeat(np.arange(v), 4)).astype(np.uint32))
    bone_nodes = np.flatnonzero(nodes.is_bone).astype(np.int32)
    joints = rng.integers(0, bones, size=(v, influences)).astype(np.uint16)
    weights = rng.random((v, influences)).astype(np.float32) + 0.01
    if influences > 4:
        joints[::2, 4:] = 0
        weights[::2, 4:] = 0.0
    weights /= weights.sum(axis=1, keepdims=True)
    inverse_bind = np.tile(np.eye(4, dtype=np.float32), (bones, 1, 1))
    inverse_bind[:, :3, 3] = rng.normal(size=(bones, 3))
    skin = Skin(0, joints, weights, bone_nodes, inverse_bind)
    per_clip = max(1, keys // clips)
    made = [_clip(f"clip_{c}", bone_nodes, per_clip, quantised=c > 0, rng=rng)
            for c in range(clips)]
    metadata = {"source": "synthetic.fbx", "source_sha256": "0" * 64,
                "converter_version": "synthetic", "options": {"seed": seed},
                "source_to_engine": np.eye(4, dtype=np.float32)}
    return Asset(nodes, [mesh], [skin], made, metadata)


def _clip(name: str, bone_nodes: np.ndarray, keys: int, *, quantised: bool,
          rng: np.random.Generator) -> Clip:
    """Every channel of each bone animated; every 7th track one key, the others keyed at random
    frames; values float32 verbatim, or quantised (step 2^-12, rotations in varied layouts)
    as first, second or third differences."""
    tracks = [(int(b), ch) for b in bone_nodes for ch in (TRANSLATION, ROTATION, SCALE)]
    constant = len(tracks) // 7
    per_track = max(1, (keys - constant) // max(1, len(tracks) - constant))
    frames_total = max(per_track, 2 * per_track)
    stored = []
    for i, (node, channel) in enumerate(tracks):
        count = 1 if i % 7 == 6 else per_track
        frames = np.sort(rng.choice(np.arange(1, frames_total), count - 1, replace=False))
        frames = np.concatenate([[0], frames])[:count]
        values = _unit(rng.normal(size=(count, 4))) if channel == ROTATION else \
            rng.normal(size=(count, 3)).astype(np.float32)
        if not quantised:
            stored.append(TrackData(node, channel, FOUR if channel == ROTATION else 0, RAW, 0,
                                    frames, values))
            continue
        layout = i % 5 if channel == ROTATION else 0
        stored.append(TrackData(node, channel, layout, 1 + i % 3, 96, frames,
                                quantise(values, channel, layout, 96)))
    records, widths, bits = encode_tracks(stored, frames_total)
    return Clip(name, duration=(frames_total - 1) / 30.0, sample_rate=30.0, source_fps=30.0,
                start_time=0.0, frames=frames_total, tracks=records, widths=widths, bits=bits)


def _unit(q: np.ndarray) -> np.ndarray:
    return (q / np.linalg.norm(q, axis=1, keepdims=True)).astype(np.float32)


def _depths(parents: np.ndarray) -> np.ndarray:
    depth = np.zeros(len(parents), np.int32)
    for i, p in enumerate(parents):
        depth[i] = 0 if p < 0 else depth[p] + 1
    return depth


def _depth_order(parents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows sorted by depth (stable), and the parents renumbered to that order."""
    order = np.argsort(_depths(parents), kind="stable")
    new_index = np.empty_like(order)
    new_index[order] = np.arange(len(order))
    remapped = np.where(parents[order] < 0, -1, new_index[np.maximum(parents[order], 0)])
    return order, remapped.astype(np.int32)
