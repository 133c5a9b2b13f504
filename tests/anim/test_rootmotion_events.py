"""Root motion and clip events against plain numpy written here: the distance over N loops,
the character staying in place relative to its transform, blended deltas, yaw; every event
crossing counted once with loops, negative speed and large steps (brute-force enumeration)."""

from __future__ import annotations

import numpy as np
import pytest
from rig import make_clip, qmul, rig_nodes, world
from sinewy.anim import Animator
from sinewy.anim.graph import Blend, ClipNode, Graph, RootMotion
from sinewy.anim.player import GraphPlayer

DT = 1 / 30


@pytest.fixture(scope="module")
def rig():
    nodes = rig_nodes(seed=4)
    walk = make_clip("walk", 25, 2, travel=0.8)
    run = make_clip("run", 16, 3, travel=1.3)
    turn = make_clip("turn", 31, 6, travel=0.5, turn=0.9)
    return nodes, {"walk": walk, "run": run, "turn": turn}


def hips_model(nodes, keys, frames, time):
    """The hips' model-space position and yaw at ``time`` (clip sampled by hand, world by
    hand: rig.world), from the keyed values."""
    f = np.clip(time * 30.0, 0, frames - 1)
    i = min(int(f), frames - 2)
    u = f - i
    t = nodes.translation.astype(float).copy()
    r = nodes.rotation.astype(float).copy()
    t[1] = keys[(1, 0)][i] * (1 - u) + keys[(1, 0)][i + 1] * u
    from rig import slerp64

    r[1] = slerp64(keys[(1, 1)][i], keys[(1, 1)][i + 1], u)
    m = world(nodes.parents, t, r, nodes.scale.astype(float))[1]
    return m[:3, 3], twist(qmul(r[0], r[1]))


def twist(q: np.ndarray) -> float:
    """The yaw of a model-space rotation: the angle of its twist about y."""
    return float(2 * np.arctan2(q[1], q[3]))


def player_for(rig, node, count=1, **motion):
    nodes, made = rig
    clips = [c for c, _ in made.values()]
    animators = [Animator(nodes, clips) for _ in range(count)]
    return GraphPlayer(Graph(node, root_motion=RootMotion("hips", **motion)), animators)


def test_distance_over_loops_is_loops_times_the_displacement(rig) -> None:
    nodes, made = rig
    clip, keys = made["walk"]
    speeds = np.array([1.0, -1.0, 7.3, -31.7])  # forward, backward, loops in one step
    player = player_for(rig, ClipNode("walk"), count=4, yaw=False)
    player.speed[:] = speeds
    start, _ = hips_model(nodes, keys, clip.frames, 0.0)
    end, _ = hips_model(nodes, keys, clip.frames, clip.duration)
    per_loop = (end - start) * [1, 0, 1]
    travelled = np.zeros((4, 3))
    loops = 5
    steps = round(loops * clip.duration / DT)
    hips = []
    for _ in range(steps):
        player.advance(DT)
        travelled += player.root_delta[:, :3]
        hips.append(animators_hips(player))
    expected = speeds[:, None] * loops * per_loop
    assert np.abs(travelled - expected).max() < 1e-3  # 1 mm
    hips = np.array(hips)  # (frames, M, 3): the extracted pose stays in place on x and z
    assert np.abs(hips[..., [0, 2]] - start[[0, 2]]).max() < 1e-5


def animators_hips(player):
    return np.array([a.world[1, :3, 3] for a in player.animators])


def test_blended_clips_blend_their_deltas(rig) -> None:
    nodes, made = rig
    player = player_for(rig, Blend(("walk", "run"), (0.25, 0.75)), yaw=False)
    t = 0.0
    for _ in range(8):
        player.advance(DT)
        walk = [hips_model(nodes, made["walk"][1], made["walk"][0].frames, x)[0]
                for x in (t, t + DT)]
        run = [hips_model(nodes, made["run"][1], made["run"][0].frames, x)[0]
               for x in (t, t + DT)]
        t += DT
        expected = (0.25 * (walk[1] - walk[0]) + 0.75 * (run[1] - run[0])) * [1, 0, 1]
        assert np.abs(player.root_delta[0, :3] - expected).max() < 1e-5


def frame_matrix(position: np.ndarray, yaw: float) -> np.ndarray:
    """A 4x4 ground frame: at ``position``'s x and z, turned ``yaw`` about y."""
    m = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    m[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    m[[0, 2], 3] = position[[0, 2]]
    return m


@pytest.mark.parametrize("speed", [1.0, -1.0, 5.3, -47.3])
def test_yaw_and_travel_put_the_character_where_the_clip_goes(rig, speed) -> None:
    nodes, made = rig
    clip, keys = made["turn"]
    d = clip.duration
    player = player_for(rig, ClipNode("turn"))
    player.speed[:] = speed

    def ground(time):
        return frame_matrix(*hips_model(nodes, keys, clip.frames, time))

    start = ground(0.0)
    loop = ground(d) @ np.linalg.inv(start)  # one whole loop's motion, as a matrix
    transform = np.eye(4)  # the character's transform, moved by the deltas
    for frame in range(1, 70):
        player.advance(DT)
        dx, _, dz, dyaw = player.root_delta[0]
        step = frame_matrix(np.array([dx, 0, dz]), dyaw)
        transform = transform @ step
        u = frame * DT * speed
        k, r = int(np.floor(u / d)), u - np.floor(u / d) * d
        true = np.linalg.matrix_power(loop, k) @ ground(r)
        # the pose's ground frame (its hips) placed by the transform is the clip's, unwrapped
        hips = player.animators[0].world[1]
        rotation = player.animators[0].pose.rotation
        placed = transform @ frame_matrix(hips[:3, 3], twist(qmul(rotation[0], rotation[1])))
        assert np.abs(placed - true).max() < 1e-4, frame


def occurrences(u0: float, u1: float, at: float, duration: float) -> int:
    """Brute force: the event's unwrapped times e + k*d that the move from u0 to u1 arrives
    at or passes."""
    times = at + duration * np.arange(-400, 400)
    if u1 >= u0:
        return int(((times > u0) & (times <= u1)).sum())
    return int(((times >= u1) & (times < u0)).sum())


@pytest.mark.parametrize("loop", [True, False])
def test_each_event_crossing_is_sent_exactly_once(rig, loop) -> None:
    nodes, made = rig
    clip = made["walk"][0]
    d = clip.duration
    graph = Graph(ClipNode("walk", loop=loop), events={"walk": {"left": 0.1, "right": 0.5,
                                                                "start": 0.0}})
    speeds = np.array([1.0, -1.0, 6.1, -9.7, 0.0])
    animators = [Animator(nodes, [c for c, _ in made.values()]) for _ in speeds]
    player = GraphPlayer(graph, animators)
    player.speed[:] = speeds
    rng = np.random.default_rng(3)
    unwrapped = np.zeros(len(speeds))
    for _ in range(80):
        dt = float(rng.uniform(0.001, 0.09))
        if rng.random() < 0.1:
            player.speed[:] = -player.speed  # scrub backwards
        new = unwrapped + dt * player.speed
        if not loop:
            new = np.clip(new, 0.0, d)
        player.advance(dt)
        got = {(e.index, e.name): e.count for e in player.events}
        for m in range(len(speeds)):
            for name, at in (("left", 0.1), ("right", 0.5), ("start", 0.0)):
                want = occurrences(unwrapped[m], new[m], at, d) if loop else \
                    int((unwrapped[m] < at <= new[m]) or (new[m] <= at < unwrapped[m]))
                assert got.get((m, name), 0) == want, (m, name, unwrapped[m], new[m])
        unwrapped = new
        assert all(e.animator is animators[e.index] and e.clip == "walk"
                   for e in player.events)


def test_events_come_from_the_clips_that_weigh_in(rig) -> None:
    nodes, made = rig
    graph = Graph(Blend(("walk", "run"), ("a", "b")), parameters={"a": 1.0, "b": 0.0},
                  events={"walk": {"w": 0.2}, "run": {"r": 0.2}})
    animators = [Animator(nodes, [c for c, _ in made.values()])]
    player = GraphPlayer(graph, animators)
    names = []
    for frame in range(60):
        if frame == 30:
            player.set("a", 0.2)
            player.set("b", 0.8)
        player.advance(DT)
        names += [(frame >= 30, e.name) for e in player.events]
    assert {n for late, n in names if not late} == {"w"}
    assert {n for late, n in names if late} == {"r"}
