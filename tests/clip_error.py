"""An independent measure of what clip reduction costs, for tests and benchmarks.

ACL's error, written from its definition with nothing but numpy (no code of the reducer, the
runtime or sinewy.core.math): every node has three virtual vertices on its local x, y and z axes,
3 cm from the node in model space at rest; at each frame, the error of a node is the farthest
any of its vertices lies from where the raw clip puts it, the whole hierarchy composed
``world = parent_world @ T @ R @ S`` one node at a time.
"""

from __future__ import annotations

import numpy as np

SHELL_M = 0.03


def matrices(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Local ``T @ R @ S`` (float64 ``(..., 4, 4)``) from translations, xyzw quaternions (made
    unit) and scales."""
    q = np.asarray(r, dtype=np.float64)
    x, y, z, w = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rotation = np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)
    out = np.zeros((*q.shape[:-1], 4, 4))
    out[..., :3, :3] = rotation * np.asarray(s, dtype=np.float64)[..., None, :]
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def model(parents: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Model-space matrices of ``(..., N, 4, 4)`` local ones, node by node (parents first)."""
    world = local.copy()
    for i, parent in enumerate(np.asarray(parents).tolist()):
        if parent >= 0:
            world[..., i, :, :] = world[..., parent, :, :] @ local[..., i, :, :]
    return world


def vertices(parents: np.ndarray, rest: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """Per node, its three virtual vertices in its local space (homogeneous ``(N, 3, 4)``): on
    its axes, ``SHELL_M`` from it in model space at rest."""
    world = model(parents, matrices(*rest))
    length = np.linalg.norm(world[:, :3, :3], axis=1)  # (N, 3): what each local axis becomes
    points = np.zeros((len(length), 3, 4))
    for axis in range(3):
        points[:, axis, axis] = SHELL_M / np.where(length[:, axis] > 1e-8, length[:, axis], 1.0)
    points[:, :, 3] = 1.0
    return points


def frame_errors(parents: np.ndarray, rest: tuple[np.ndarray, np.ndarray, np.ndarray],
                 reference: tuple[np.ndarray, np.ndarray, np.ndarray],
                 played: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """Per frame and node (metres, ``(F, N)``), the largest distance between the virtual
    vertices posed by ``reference`` and by ``played`` (local T, R, S ``(F, N, 3|4|3)`` each)."""
    local_points = vertices(parents, rest)
    out = []
    for lo in range(0, len(reference[0]), 64):  # a few frames at a time: bounded memory
        part = [tuple(a[lo:lo + 64] for a in pose) for pose in (reference, played)]
        a, b = (np.einsum("fnij,naj->fnai", model(parents, matrices(*pose)), local_points)
                for pose in part)
        out.append(np.linalg.norm(a - b, axis=-1).max(axis=-1))
    return np.concatenate(out)


def skinned_gap(asset, a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> float:
    """The largest distance (m) between any skinned vertex of ``asset`` (an ``Asset``) posed by
    ``a`` and by ``b`` (local T, R, S per frame), linear blend skinning written out here:
    ``sum_m w_m (world[bone] @ inverse_bind) @ p``."""
    worst = 0.0
    for lo in range(0, len(a[0]), 8):
        worlds = [model(asset.nodes.parents, matrices(*(x[lo:lo + 8] for x in pose)))
                  for pose in (a, b)]
        for skin in asset.skins:
            mesh = asset.meshes[skin.mesh]
            p = np.c_[mesh.positions.astype(np.float64), np.ones(len(mesh.positions))]
            bind = skin.inverse_bind.astype(np.float64)
            gap = worlds[0][:, skin.bones] @ bind - worlds[1][:, skin.bones] @ bind  # (f, K)
            moved = np.zeros((gap.shape[0], len(p), 3))
            for slot in range(skin.joints.shape[1]):
                used = skin.weights[:, slot] > 0
                per = np.einsum("fvij,vj->fvi", gap[:, skin.joints[used, slot], :3], p[used])
                moved[:, used] += skin.weights[used, slot, None] * per
            worst = max(worst, float(np.linalg.norm(moved, axis=-1).max(initial=0.0)))
    return worst
