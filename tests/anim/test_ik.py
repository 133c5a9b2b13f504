"""Two-bone IK and aim against plain numpy written here: reachable targets reached within
1e-4 m with bone lengths kept and the bend towards the pole, unreachable ones pointed at, soft
reach, the aim axis on the target within 1e-3 rad, limits, roll towards up, weights; batched
over many characters posed by a clip at different times."""

from __future__ import annotations

import numpy as np
import pytest
from rig import make_clip, rig_nodes, world
from sinewy.anim import Animator
from sinewy.anim.ik import AimIK, TwoBoneIK

M = 40
UPPER, MIDDLE, END = 3, 5, 10  # leg_l, shin_l, foot_l


@pytest.fixture(scope="module")
def rig():
    return rig_nodes(seed=5), make_clip("walk", 25, 2)[0]


def crowd(rig):
    nodes, clip = rig
    return [Animator(nodes, [clip], clip, time=t)
            for t in np.random.default_rng(0).uniform(0, clip.duration, M)]


def model(animator):
    pose = animator.pose
    return world(animator.skeleton.parents, pose.translation.astype(float),
                 pose.rotation.astype(float), pose.scale.astype(float))


def angle(u, v):
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def test_two_bone_reaches_keeps_lengths_and_bends_to_the_pole(rig) -> None:
    animators = crowd(rig)
    before = np.array([model(a) for a in animators])
    pa, pb, pc = (before[:, i, :3, 3] for i in (UPPER, MIDDLE, END))
    l1, l2 = np.linalg.norm(pb - pa, axis=1), np.linalg.norm(pc - pb, axis=1)
    rng = np.random.default_rng(1)
    direction = rng.normal(size=(M, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    low, high = np.abs(l1 - l2) + 0.01, l1 + l2 - 0.01
    distance = rng.uniform(low, high)
    distance[:5] = (l1 + l2)[:5] * rng.uniform(1.2, 3.0, 5)  # out of reach
    target = pa + direction * distance[:, None]
    pole = pa + rng.normal(size=(M, 3))
    ik = TwoBoneIK(animators, "leg_l", "shin_l", "foot_l")
    ik.target[:], ik.pole[:] = target, pole
    ik.batch.pose()
    after = np.array([model(a) for a in animators])
    qa, qb, qc = (after[:, i, :3, 3] for i in (UPPER, MIDDLE, END))
    np.testing.assert_allclose(qa, pa, atol=1e-6)  # the upper joint stays
    np.testing.assert_allclose(np.linalg.norm(qb - qa, axis=1), l1, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(qc - qb, axis=1), l2, atol=1e-5)
    assert np.linalg.norm(qc - target, axis=1)[5:].max() < 1e-4
    assert angle(qc - qa, target - qa)[:5].max() < 1e-4  # pointed at, fully stretched
    np.testing.assert_allclose(np.linalg.norm(qc - qa, axis=1)[:5], (l1 + l2)[:5], atol=1e-5)
    # the middle joint lies in the plane of (upper, target, pole), on the pole's side
    axis = (target - pa) / np.linalg.norm(target - pa, axis=1, keepdims=True)
    side = pole - pa - np.sum((pole - pa) * axis, 1, keepdims=True) * axis
    bend = qb - qa - np.sum((qb - qa) * axis, 1, keepdims=True) * axis
    normal = np.cross(axis, side)
    assert np.abs(np.sum(bend * normal, 1) / np.linalg.norm(normal, axis=1))[5:].max() < 1e-4
    assert (np.sum(bend * side, 1)[5:] > 0).all()
    # joints outside the chain are untouched
    others = [i for i in range(12) if i not in (UPPER, MIDDLE, END)]
    np.testing.assert_allclose(after[:, others], before[:, others], atol=1e-6)


def test_two_bone_weight_and_soft_reach(rig) -> None:
    animators = crowd(rig)
    before = np.array([model(a) for a in animators])
    pa, pb, pc = (before[:, i, :3, 3] for i in (UPPER, MIDDLE, END))
    reach = np.linalg.norm(pb - pa, axis=1) + np.linalg.norm(pc - pb, axis=1)
    soft = 0.05
    ik = TwoBoneIK(animators, "leg_l", "shin_l", "foot_l", soft=soft)
    fraction = np.linspace(0.5, 1.5, M)
    ik.target[:] = pa + np.array([0, -1.0, 0]) * (reach * fraction)[:, None]
    ik.weight[:3] = 0.0
    ik.batch.pose()
    after = np.array([model(a) for a in animators])
    np.testing.assert_allclose(after[:3], before[:3], atol=1e-6)  # weight 0: untouched
    got = np.linalg.norm(after[:, END, :3, 3] - pa, axis=1)[3:]
    wanted = (reach * fraction)[3:]
    inside = wanted <= reach[3:] - soft
    np.testing.assert_allclose(got[inside], wanted[inside], atol=1e-4)
    assert (got[~inside] < wanted[~inside]).all() and (got[~inside] < reach[3:][~inside]).all()
    assert (got[~inside] >= reach[3:][~inside] - soft - 1e-6).all()
    assert (np.diff(got) >= -1e-6).all()  # farther targets, farther reach


def test_aim_points_the_axis_within_limits_and_rolls_to_up(rig) -> None:
    animators = crowd(rig)
    before = np.array([model(a) for a in animators])
    axis = np.array([0.0, 0.0, 1.0])
    eye = before[:, 8, :3, 3]
    rng = np.random.default_rng(2)
    target = eye + rng.normal(size=(M, 3)) * 2
    look = AimIK(animators, ["neck", "head"], axis=axis, shares=(0.4, 0.6))
    look.target[:] = target
    look.batch.pose()
    after = np.array([model(a) for a in animators])
    pointing = after[:, 8, :3, :3] @ axis
    assert angle(pointing, target - after[:, 8, :3, 3]).max() < 1e-3
    # roll: the head's up lies towards the world's up in the plane across the axis
    side = np.cross(axis, [0, 1.0, 0])
    local_up = np.cross(side, axis)
    up = after[:, 8, :3, :3] @ local_up
    flat = np.array([0, 1.0, 0]) - np.sum(pointing * [0, 1.0, 0], 1, keepdims=True) * pointing
    assert angle(up, flat).max() < 1e-3
    # both joints turned (the neck took a share)
    assert (np.abs(after[:, 6, :3, :3] - before[:, 6, :3, :3]).max(axis=(1, 2)) > 1e-3).all()


def test_aim_limit_and_weight(rig) -> None:
    animators = crowd(rig)
    before = np.array([model(a) for a in animators])
    axis = np.array([0.0, 0.0, 1.0])
    start = before[:, 8, :3, :3] @ axis
    eye = before[:, 8, :3, 3]
    rng = np.random.default_rng(3)
    target = eye + rng.normal(size=(M, 3))
    look = AimIK(animators, ["neck", "head"], axis=axis, up=None, limit=0.3)
    look.target[:] = target
    look.weight[:2] = 0.0
    look.batch.pose()
    after = np.array([model(a) for a in animators])
    np.testing.assert_allclose(after[:2], before[:2], atol=1e-6)
    pointing = after[2:, 8, :3, :3] @ axis
    turned = angle(pointing, start[2:])
    wanted = angle(target[2:] - after[2:, 8, :3, 3], start[2:])
    assert (turned <= 0.3 + 1e-4).all()
    far = wanted > 0.35
    assert far.any() and np.abs(turned[far] - 0.3).max() < 1e-3
    assert angle(pointing[~far], (target[2:] - after[2:, 8, :3, 3])[~far]).max() < 1e-3
    # turned towards the target: in the plane of the start direction and the target
    normal = np.cross(start[2:], target[2:] - after[2:, 8, :3, 3])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    assert np.abs(np.sum(pointing * normal, 1))[far].max() < 2e-2
