"""Animation graphs against plain numpy written here (rig.py): clip nodes over frames, blends
(weights normalised, nlerp with hemisphere correction against slerp), 1D and 2D blend spaces
in sync, additive clips, masked layers, state machines and graph files."""

from __future__ import annotations

import numpy as np
import pytest
from rig import make_clip, qmul, reference_pose, rig_nodes, same_rotation, slerp64, unit
from sinewy.anim import Animator, AnimError
from sinewy.anim.graph import (
    Add,
    Blend,
    BlendSpace1D,
    BlendSpace2D,
    ClipNode,
    Graph,
    Layer,
    Mask,
    StateMachine,
    Transition,
)
from sinewy.anim.graphfile import GraphFileError, load_graph
from sinewy.anim.player import GraphPlayer

DT = 1 / 30


@pytest.fixture(scope="module")
def rig():
    nodes = rig_nodes()
    made = {name: make_clip(name, frames, seed, travel=travel, scale=True)
            for name, frames, seed, travel in (("idle", 31, 1, 0.0), ("walk", 25, 2, 0.8),
                                              ("run", 16, 3, 1.2), ("wave", 20, 4, 0.0),
                                              ("jump", 12, 5, 0.0))}
    return nodes, {k: v[0] for k, v in made.items()}, {k: (v[1], v[0].frames)
                                                       for k, v in made.items()}


def players(rig, graph, count=3):
    nodes, clips, _ = rig
    animators = [Animator(nodes, list(clips.values())) for _ in range(count)]
    return GraphPlayer(graph, animators), animators


def ref(rig, name, time):
    nodes, _, keys = rig
    return reference_pose(nodes, *keys[name], time)


def nlerp_ref(poses, weights):
    """Weighted blend: translation and scale summed, rotations flipped into the first's
    hemisphere, summed and normalised (weights normalised first)."""
    w = np.asarray(weights, float) / np.sum(weights)
    t = sum(wi * p[0] for wi, p in zip(w, poses, strict=True))
    s = sum(wi * p[2] for wi, p in zip(w, poses, strict=True))
    lead = poses[0][1]
    r = sum(wi * np.where(np.sum(p[1] * lead, -1, keepdims=True) < 0, -1, 1) * p[1]
            for wi, p in zip(w, poses, strict=True))
    return t, unit(r), s


def close(animator, expected, tol=2e-5):
    t, r, s = expected
    pose = animator.pose
    assert np.abs(pose.translation - t).max() < tol
    assert same_rotation(pose.rotation, r).max() < 10 * tol
    assert np.abs(pose.scale - s).max() < tol


def test_clip_node_plays_its_clip_over_frames_with_speed_and_loop(rig) -> None:
    player, animators = players(rig, Graph(ClipNode("walk", speed=1.3)))
    player.speed[:] = [1.0, 2.0, -1.0]
    duration = rig[1]["walk"].duration
    for frame in range(1, 40):
        player.advance(DT)
        for i, factor in enumerate((1.3, 2.6, -1.3)):
            close(animators[i], ref(rig, "walk", (frame * DT * factor) % duration))


def test_blend_normalises_weights_and_nlerps_within_a_bound_of_slerp(rig) -> None:
    graph = Graph(Blend(("idle", "walk"), ("a", "b")), parameters={"a": 1.0, "b": 1.0})
    player, animators = players(rig, graph)
    player.parameters["a"][:] = [0.3, 3.0, 0.0]
    player.parameters["b"][:] = [0.7, 7.0, 2.0]
    for frame in range(1, 12):
        player.advance(DT)
        idle, walk = ref(rig, "idle", frame * DT), ref(rig, "walk", frame * DT)
        for i in range(2):  # 0.3/0.7 and 3/7: the same blend
            close(animators[i], nlerp_ref([idle, walk], [0.3, 0.7]))
            # nlerp against slerp: within 0.01 rad for these inputs (up to 0.97 rad apart)
            assert same_rotation(animators[i].pose.rotation,
                                 slerp64(idle[1], walk[1], 0.7)).max() < 1e-2
        close(animators[2], walk)


def test_blend_corrects_the_hemisphere_of_negated_quaternions(rig) -> None:
    nodes, clips, keys = rig
    walk_keys, frames = keys["walk"]
    flipped = {k: (-v if k[1] == 1 else v) for k, v in walk_keys.items()}
    from sinewy.core.assets.clipcodec import RAW, TrackData, encode_tracks
    from sinewy.core.assets.quantise import FOUR

    tracks = [TrackData(n, c, FOUR if c == 1 else 0, RAW, 0, np.arange(frames),
                        v.astype(np.float32)) for (n, c), v in sorted(flipped.items())]
    records, widths, bits = encode_tracks(tracks, frames)
    from sinewy.core.assets import Clip

    negated = Clip("negwalk", clips["walk"].duration, 30.0, 30.0, 0.0, frames, records, widths,
                   bits)
    animators = [Animator(nodes, [clips["idle"], negated])]
    player = GraphPlayer(Graph(Blend(("idle", "negwalk"), (0.5, 0.5))), animators)
    player.advance(DT * 3)
    close(animators[0], nlerp_ref([ref(rig, "idle", DT * 3), ref(rig, "walk", DT * 3)],
                                  [0.5, 0.5]))


def test_blend_space_1d_weights_and_phases_in_sync(rig) -> None:
    graph = Graph(BlendSpace1D("speed", [(0.0, "idle"), (1.5, "walk"), (4.0, "run")]),
                  parameters={"speed": 0.0})
    player, animators = players(rig, graph, count=4)
    speeds = np.array([0.0, 1.0, 3.0, 9.0])
    player.parameters["speed"][:] = speeds
    durations = np.array([rig[1][n].duration for n in ("idle", "walk", "run")])
    xs = np.array([0.0, 1.5, 4.0])
    phase = np.zeros(4)
    for _ in range(30):
        weights = np.zeros((4, 3))
        for m, x in enumerate(speeds):
            x = min(max(x, 0.0), 4.0)
            i = 0 if x <= 1.5 else 1
            f = (x - xs[i]) / (xs[i + 1] - xs[i])
            weights[m, i], weights[m, i + 1] = 1 - f, f
        phase = (phase + DT * (weights / durations).sum(axis=1)) % 1.0
        player.advance(DT)
        for m in range(4):
            poses = [ref(rig, n, phase[m] * d) for n, d in zip(("idle", "walk", "run"),
                                                               durations, strict=True)]
            live = weights[m] > 0
            close(animators[m], nlerp_ref([p for p, k in zip(poses, live, strict=True) if k],
                                          weights[m][live]))
    # every clip of the space at the same phase
    apart = (player.times / durations - phase[:, None] + 0.5) % 1.0 - 0.5
    assert np.abs(apart).max() < 1e-9
    assert phase.min() < 0.5 < phase.max()


def test_blend_space_2d_exact_at_points_and_weights_sum_to_one(rig) -> None:
    points = [((0.0, 0.0), "idle"), ((0.0, 1.0), "walk"), ((1.0, 0.0), "run"),
              ((-1.0, 0.0), "wave")]
    graph = Graph(BlendSpace2D(("x", "y"), points, sync=False),
                  parameters={"x": 0.0, "y": 0.0})
    player, animators = players(rig, graph, count=4)
    player.parameters["x"][:] = [0.0, 1.0, -1.0, 0.4]
    player.parameters["y"][:] = [1.0, 0.0, 0.0, 0.3]
    player.advance(DT)
    for m, name in enumerate(("walk", "run", "wave")):
        close(animators[m], ref(rig, name, DT))
    weights = player._root.weights(player)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    assert (weights >= 0).all() and (weights[3, :3] > 0).all()
    # gradient band interpolation, written out for the point (0.4, 0.3)
    at = np.array([p for p, _ in points])
    x = np.array([0.4, 0.3])
    expected = np.array([min(1.0, *(np.clip(1 - (x - at[i]) @ (at[j] - at[i]) /
                                            ((at[j] - at[i]) @ (at[j] - at[i])), 0, 1)
                                    for j in range(4) if j != i)) for i in range(4)])
    np.testing.assert_allclose(weights[3], expected / expected.sum(), atol=1e-12)


def test_additive_clip_on_its_own_reference_pose_gives_itself(rig) -> None:
    graph = Graph(Add(ClipNode("walk", speed=0.0),  # the reference pose: walk's first frame
                      ClipNode("walk", additive=True)))
    player, animators = players(rig, graph)
    for frame in range(1, 20):
        player.advance(DT)
        close(animators[0], ref(rig, "walk", frame * DT))


def test_additive_against_another_clips_frame_by_weight(rig) -> None:
    graph = Graph(Add("idle", ClipNode("wave", additive=True, reference="jump",
                                       reference_time=0.1), "w"), parameters={"w": 0.5})
    player, animators = players(rig, graph, count=1)
    player.advance(DT * 4)
    base, wave, jump = ref(rig, "idle", DT * 4), ref(rig, "wave", DT * 4), ref(rig, "jump", 0.1)
    delta_r = qmul(jump[1] * np.array([-1, -1, -1, 1]), wave[1])
    half = slerp64(np.tile([0, 0, 0, 1.0], (len(delta_r), 1)), delta_r, 0.5)
    expected = (base[0] + 0.5 * (wave[0] - jump[0]), qmul(base[1], half),
                base[2] + 0.5 * (wave[2] - jump[2]))
    close(animators[0], expected)


def test_layer_mask_leaves_joints_outside_untouched(rig) -> None:
    graph = Graph(Layer("walk", "wave", "on", Mask(("chest",), ("arm_r",))),
                  parameters={"on": 1.0})
    player, animators = players(rig, graph, count=2)
    player.parameters["on"][1] = 0.5
    inside = [4, 6, 8]  # chest, neck, head (arm_r, hand_r and fore_r excluded)
    outside = [i for i in range(12) if i not in inside]
    for frame in range(1, 10):
        player.advance(DT)
        walk, wave = ref(rig, "walk", frame * DT), ref(rig, "wave", frame * DT)
        pose = animators[0].pose
        assert np.abs(pose.rotation[outside] - walk[1][outside]).max() < 1e-6
        assert np.abs(pose.translation[outside] - walk[0][outside]).max() < 1e-6
        assert same_rotation(pose.rotation[inside], wave[1][inside]).max() < 1e-4
        half = animators[1].pose
        assert same_rotation(half.rotation[inside],
                             slerp64(walk[1], wave[1], 0.5)[inside]).max() < 1e-4
        assert np.abs(half.rotation[outside] - walk[1][outside]).max() < 1e-6


def test_state_machine_conditions_crossfades_and_end_of_clip(rig) -> None:
    machine = StateMachine(
        {"idle": "idle", "walk": "walk", "jump": ClipNode("jump", loop=False)},
        [Transition("idle", "walk", 0.2, "speed > 0.5"),
         Transition("walk", "idle", 0.2, "speed <= 0.5"),
         Transition("*", "jump", 0.1, "jump"),
         Transition("jump", "idle", 0.3, at_end=True)])
    graph = Graph(machine, parameters={"speed": 0.0, "jump": 0.0})
    player, animators = players(rig, graph, count=2)
    jump_length = rig[1]["jump"].duration
    STEP = 0.031  # off the clips' frame grid: no time lands exactly on a loop end
    # a reference clock: state, time in it, previous state and its time, fade
    state = [["idle", 0.0, None, 0.0, 0.0, 0.0] for _ in range(2)]
    for frame in range(60):
        if frame == 5:
            player.parameters["speed"][0] = 1.0
        if frame == 20:
            player.parameters["jump"][1] = 1.0
        if frame == 22:
            player.parameters["jump"][1] = 0.0
        for m in range(2):
            s = state[m]
            s[4] += STEP
            fading = s[4] < s[5]
            speed, jump = player.parameters["speed"][m], player.parameters["jump"][m]
            ended = s[0] == "jump" and s[1] >= jump_length
            go = None
            if not fading:
                if s[0] == "idle" and speed > 0.5:
                    go = ("walk", 0.2)
                elif s[0] == "walk" and speed <= 0.5:
                    go = ("idle", 0.2)
                elif s[0] != "jump" and jump:
                    go = ("jump", 0.1)
                elif s[0] == "jump" and ended:
                    go = ("idle", 0.3)
            if go:
                s[:] = [go[0], 0.0, s[0], s[1], 0.0, go[1]]
            s[1] += STEP
            s[3] += STEP
        player.advance(STEP)
        for m in range(2):
            name, time, old, old_time, elapsed, length = state[m]
            assert player.state(m) == name

            def at(clip, t):
                d = rig[1][clip].duration
                return ref(rig, clip, min(t, d) if clip == "jump" else t % d)
            pose = at(name, time)
            f = 1.0 if length <= 0 else min(elapsed / length, 1.0)
            if f < 1.0:
                pose = nlerp_ref([at(old, old_time), pose], [1 - f, f])
            close(animators[m], pose, tol=5e-5)
    assert [s[0] for s in state] == ["walk", "idle"]


def test_graph_file_loads_the_same_graph(tmp_path, rig) -> None:
    path = tmp_path / "hero.graph.toml"
    path.write_text("""
output = "main"
[parameters]
speed = 0.0
wave = 1.0
[events.walk]
step = 0.2
[nodes.move]
type = "blend1d"
parameter = "speed"
points = [[0.0, "idle"], [1.5, "walk"], [4.0, "run"]]
[nodes.waving]
type = "clip"
clip = "wave"
additive = true
[nodes.main]
type = "add"
base = "move"
delta = "waving"
weight = "wave"
mask = { include = ["chest"] }
""")
    loaded = load_graph(path)
    code = Graph(Add(BlendSpace1D("speed", [(0, "idle"), (1.5, "walk"), (4, "run")]),
                     ClipNode("wave", additive=True), "wave", Mask(("chest",))),
                 parameters={"speed": 0.0, "wave": 1.0}, events={"walk": {"step": 0.2}})
    assert loaded == code
    a, first = players(rig, loaded, count=2)
    b, second = players(rig, code, count=2)
    for player in (a, b):
        player.parameters["speed"][:] = [0.7, 2.5]
    for _ in range(10):
        a.advance(DT)
        b.advance(DT)
    for x, y in zip(first, second, strict=True):
        np.testing.assert_array_equal(x.pose.rotation, y.pose.rotation)


@pytest.mark.parametrize(("text", "message"), [
    ("output = 3", "output: expected a str"),
    ('output = "a"\n[nodes.a]\ntype = "blend9"', "nodes.a: type 'blend9'"),
    ('output = "a"\n[nodes.a]\ntype = "add"\nbase = "a"\ndelta = "x"', "refers to itself"),
    ('output = "a"\n[nodes.a]\ntype = "clip"\nclip = "idle"\nspeed = "fast"', "speed 'fast'"),
    ('output = "a"\n[nodes.a]\ntype = "blend1d"\nparameter = "v"\npoints = [[0, "idle"]]',
     "parameters v are used but not declared"),
    ('output = "idle"\nwhat = 1', "unknown key 'what'"),
    ("output = [", "not a TOML file"),
    ('output = "a"\n[nodes.a]\ntype = "states"\nstates = ["idle"]\ntransitions = '
     '[{from = "idle", to = "idle", when = "speed >> 2"}]', "condition 'speed >> 2'"),
])
def test_bad_graph_files_get_one_line_naming_the_field(tmp_path, text, message) -> None:
    path = tmp_path / "bad.graph.toml"
    path.write_text(text)
    with pytest.raises(GraphFileError) as caught:
        load_graph(path)
    assert message in str(caught.value) and str(path) in str(caught.value)
    assert "\n" not in str(caught.value)


def test_unknown_clips_and_mismatched_skeletons_are_errors(rig) -> None:
    nodes, clips, _ = rig
    with pytest.raises(AnimError, match="no clip matches 'dance'"):
        players(rig, Graph("dance"))
    other = rig_nodes(seed=2)
    other.names[3] = "leg_left"
    with pytest.raises(AnimError, match="hierarchies differ"):
        GraphPlayer(Graph("idle"), [Animator(nodes, list(clips.values())),
                                    Animator(other, list(clips.values()))])


def test_blend_channel_weights_blend_with_the_clips(rig) -> None:
    """Face morphs: each clip's weight tracks, blended by the clips' weights (plain np.interp
    on the keys here)."""
    from dataclasses import replace

    nodes, clips, _ = rig
    keys = {"idle": ([0, 20], [0.0, 1.0]), "walk": ([0, 10, 24], [1.0, 0.0, 0.5])}
    morphing = {name: replace(clips[name], weight_channel=np.array([1], np.uint32),
                              weight_key_offset=np.array([0, len(f)], np.uint32),
                              weight_key_frames=np.array(f, np.uint16),
                              weight_values=np.array(v, np.float32))
                for name, (f, v) in keys.items()}
    animators = [Animator(nodes, list(morphing.values()), rest_weights=[0.25, 0.5])
                 for _ in range(2)]
    graph = Graph(Blend(("idle", "walk"), ("a", "b")), parameters={"a": 1.0, "b": 1.0})
    player = GraphPlayer(graph, animators)
    player.parameters["a"][:] = [1.0, 0.3]
    player.parameters["b"][:] = [0.0, 0.7]
    for frame in range(1, 15):
        player.advance(DT)
        f = frame * DT * 30
        idle, walk = (np.interp(f, *keys[n]) for n in ("idle", "walk"))
        for animator, (wa, wb) in zip(animators, [(1.0, 0.0), (0.3, 0.7)], strict=True):
            want = 0.5 + wa * (idle - 0.5) + wb * (walk - 0.5)
            np.testing.assert_allclose(animator.weights, [0.25, want], atol=1e-6)


def test_per_joint_mask_weights(rig) -> None:
    """A soft mask: chest 0.25 (and its arm), neck and head 0.75, the rest 0."""
    graph = Graph(Layer("walk", "wave", 1.0, Mask(("chest",), weights={"chest": 0.25,
                                                                       "neck": 0.75})))
    player, animators = players(rig, graph, count=1)
    per_node = np.zeros(12)
    per_node[[4, 7, 9, 11]] = 0.25  # chest, arm_r, hand_r, fore_r
    per_node[[6, 8]] = 0.75  # neck, head
    for frame in range(1, 6):
        player.advance(DT)
        walk, wave = ref(rig, "walk", frame * DT), ref(rig, "wave", frame * DT)
        want = np.array([slerp64(walk[1][i], wave[1][i], per_node[i]) for i in range(12)])
        assert same_rotation(animators[0].pose.rotation, want).max() < 1e-4
        np.testing.assert_allclose(animators[0].pose.translation,
                                   walk[0] + (wave[0] - walk[0]) * per_node[:, None], atol=1e-5)
    with pytest.raises(AnimError, match="no node 'tail'"):
        players(rig, Graph(Layer("walk", "wave", 1.0, Mask(("chest",), weights={"tail": 1}))))
