"""Clips across skeletons against plain numpy written here: retargeting onto a copy of the
skeleton with other rest proportions keeps every bone's direction and rotation, retargeting
back gives the same pose, rest rotations are compensated, names map, mismatches are named."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from rig import NAMES, make_clip, qmat, qmul, reference_pose, rig_nodes, same_rotation, world
from sinewy.anim import Animator, AnimError
from sinewy.anim.graph import ClipNode, Graph
from sinewy.anim.player import GraphPlayer
from sinewy.anim.retarget import retarget

DT = 1 / 30


@pytest.fixture(scope="module")
def rig():
    nodes = rig_nodes()
    clip, keys = make_clip("walk", 25, 2, travel=0.8, scale=True)
    return nodes, clip, keys


def play(nodes, clip, frames=9):
    animator = Animator(nodes)
    player = GraphPlayer(Graph(ClipNode(clip)), [animator])
    poses = []
    for _ in range(frames):
        player.advance(DT)
        pose = animator.pose
        poses.append((pose.translation.copy(), pose.rotation.copy(), pose.scale.copy()))
    return poses


def test_other_proportions_keep_bone_directions_and_the_round_trip_gives_the_pose(rig):
    nodes, clip, keys = rig
    lengths = np.random.default_rng(4).uniform(0.6, 1.5, len(NAMES))
    longer = rig_nodes(lengths=lengths)  # the same skeleton with other bone lengths
    moved = retarget(clip, nodes, longer)
    for frame, (t, r, s) in enumerate(play(longer, moved), start=1):
        rt, rr, rs = reference_pose(nodes, keys, clip.frames, frame * DT)
        src = world(nodes.parents, rt, rr, rs)
        dst = world(longer.parents, t.astype(float), r.astype(float), s.astype(float))
        assert same_rotation(r, rr).max() < 1e-4
        for i, p in enumerate(nodes.parents):
            if p < 0:
                continue
            a, b = src[i, :3, 3] - src[p, :3, 3], dst[i, :3, 3] - dst[p, :3, 3]
            cos = a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-12)
            assert cos > 1 - 1e-6
    back = retarget(moved, longer, nodes)
    for frame, (t, r, s) in enumerate(play(nodes, back), start=1):
        rt, rr, rs = reference_pose(nodes, keys, clip.frames, frame * DT)
        assert np.abs(t - rt).max() < 1e-5 and np.abs(s - rs).max() < 1e-5
        assert same_rotation(r, rr).max() < 1e-4


def test_rest_rotations_are_compensated_and_names_map(rig):
    nodes, clip, keys = rig
    other = copy.deepcopy(rig_nodes(seed=9))  # other rest rotations and offsets
    prefix = {name: f"mixamorig:{name}" for name in NAMES}
    other.names = [prefix[n] for n in NAMES]
    moved = retarget(clip, nodes, other, prefix)
    for frame, (_, r, _) in enumerate(play(other, moved), start=1):
        _, rr, _ = reference_pose(nodes, keys, clip.frames, frame * DT)
        animated = sorted({n for n, c in keys if c == 1})
        # the change from the rest pose, in the bone's frame, is the source's
        conj = np.array([-1, -1, -1, 1.0])
        mine = qmul(other.rotation[animated].astype(float) * conj, r[animated].astype(float))
        theirs = qmul(nodes.rotation[animated].astype(float) * conj, rr[animated])
        assert same_rotation(mine, theirs).max() < 1e-4


def test_mismatches_name_the_nodes(rig):
    nodes, clip, _ = rig
    other = copy.deepcopy(nodes)
    other.names[3] = "left_leg"
    with pytest.raises(AnimError, match="'leg_l' have no node of that name"):
        retarget(clip, nodes, other)
    small = rig_nodes()
    small.names, small.parents = small.names[:4], small.parents[:4]
    small.levels = np.array([[0, 1], [1, 2], [2, 4]], np.int32)
    for name in ("translation", "rotation", "scale", "is_bone"):
        setattr(small, name, getattr(small, name)[:4])
    with pytest.raises(AnimError, match="animates node 11, but the skeleton has 4 nodes"):
        GraphPlayer(Graph(ClipNode(clip)), [Animator(small)])


def test_model_space_plays_a_rig_whose_bones_have_other_axes_in_the_same_pose():
    nodes = rig_nodes()
    clip, keys = make_clip("walk", 25, 3, travel=0.8)
    rng = np.random.default_rng(11)
    frames = np.array([[0, 0, 0, 1.0]] + [[*rng.normal(size=3), 2.0] for _ in NAMES[1:]])
    frames /= np.linalg.norm(frames, axis=1, keepdims=True)  # a new axis frame per bone
    conj = np.array([-1, -1, -1, 1.0])
    parent = frames[np.maximum(nodes.parents, 0)] * (nodes.parents >= 0)[:, None] + \
        np.array([0, 0, 0, 1.0]) * (nodes.parents < 0)[:, None]
    other = copy.deepcopy(nodes)  # the same rest pose, each bone's axes turned by its frame
    other.rotation = qmul(qmul(parent * conj, nodes.rotation.astype(float)),
                          frames).astype(np.float32)
    other.translation = np.einsum("kij,kj->ki", qmat(parent * conj),
                                  nodes.translation.astype(float)).astype(np.float32)
    moved = retarget(clip, nodes, other, space="model")
    for frame, (t, r, s) in enumerate(play(other, moved), start=1):
        rt, rr, rs = reference_pose(nodes, keys, clip.frames, frame * DT)
        src = world(nodes.parents, rt, rr, rs)
        dst = world(other.parents, t.astype(float), r.astype(float), s.astype(float))
        assert np.abs(dst[:, :3, 3] - src[:, :3, 3]).max() < 1e-5  # every joint where it was
        turned = np.einsum("kij,kjl->kil", src[:, :3, :3], qmat(frames))
        assert np.abs(dst[:, :3, :3] - turned).max() < 1e-4  # and each bone's axes turned
    with pytest.raises(ValueError, match="space must be 'bone' or 'model'"):
        retarget(clip, nodes, other, space="world")
