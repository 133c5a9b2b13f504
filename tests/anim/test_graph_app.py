"""Graphs in an App, as a game writes them, over many frames: a crowd spawned from a file,
one GraphPlayer driving a blend space with a masked additive layer, root motion moving each
Transform, clip events read as App events, a sword attached to a hand; and the GPU world and
skinning passes giving the CPU's pose within 1e-4 of the model's size with graphs and IK."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sinewy.anim import Animator, AnimPlugin, MeshSkinner, PoseBatch, spawn_asset
from sinewy.anim.attach import attach
from sinewy.anim.events import AnimEvent
from sinewy.anim.gpu import GpuSkinning
from sinewy.anim.graph import Add, BlendSpace1D, ClipNode, Graph, Mask, RootMotion
from sinewy.anim.ik import AimIK, TwoBoneIK
from sinewy.anim.player import GraphPlayer
from sinewy.anim.stream import SkinnedMeshes
from sinewy.core.app import App, Order, Stage
from sinewy.core.assets import write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.render import Camera3D, RenderPlugin, Transform, spawn_camera
from sinewy.render.assets import LoadedAsset
from sinewy.render.submesh import MeshData, VertexSlot
from sinewy.render.transform import Transforms

pytestmark = pytest.mark.gl
DT = 1 / 30


@pytest.fixture(scope="module")
def asset():
    return synthetic_asset(vertices=120, bones=10, keys=600, clips=3, seed=6)


def chain_of_three(nodes) -> list[str]:
    parents = np.asarray(nodes.parents)
    for end in range(len(parents) - 1, 0, -1):
        mid = parents[end]
        if mid > 1 and parents[mid] > 1:
            return [nodes.names[i] for i in (parents[mid], mid, end)]
    raise AssertionError("no chain of three bones")


def graph_for(asset, **extra) -> Graph:
    names = [c.name for c in asset.clips]
    upper = asset.nodes.names[2]  # the first bone and its subtree
    return Graph(Add(BlendSpace1D("speed", [(0.0, names[0]), (1.0, names[1]),
                                            (3.0, names[2])]),
                     ClipNode(names[0], additive=True, speed=1.7), "wave", Mask((upper,))),
                 parameters={"speed": 0.0, "wave": 1.0}, **extra)


def test_gpu_world_and_skinning_match_the_cpu_with_graphs_and_ik(ctx, asset) -> None:
    batch = PoseBatch(compute_world=True)
    animators = [Animator.for_asset(asset) for _ in range(6)]
    player = GraphPlayer(graph_for(asset), animators, batch=batch)
    player.parameters["speed"][:] = np.linspace(0, 3.5, 6)
    chain = chain_of_three(asset.nodes)
    leg = TwoBoneIK(animators, *chain, batch=batch)
    look = AimIK(animators, chain[1:], batch=batch)
    for _ in range(5):
        player.advance(DT)
        leg.target[:] = [a.world[asset.nodes.names.index(chain[2]), :3, 3] + [0.1, 0.2, 0]
                         for a in animators]
        look.target[:] = [0, 2, 5]
    stream = GpuSkinning(ctx)
    loaded = LoadedAsset(Path("x.snw"), asset, [MeshData(m) for m in asset.meshes])
    instances = [SkinnedMeshes(loaded, a, [VertexSlot(stream) for _ in asset.meshes])
                 for a in animators]
    stream.layout(batch, instances)
    stream.run(batch)
    ctx.finish()
    rows = np.frombuffer(stream._gl["worlds"].read(), np.float32)[:len(batch.world) * 12]
    skinner = MeshSkinner(asset)
    positions, normals = skinner.outputs()
    rest = np.concatenate(skinner.skin(Animator(asset.nodes).world, positions))
    size = float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))
    np.testing.assert_allclose(rows.reshape(-1, 3, 4), batch.world_matrices()[:, :3, :],
                               atol=1e-4 * size)
    for instance in instances:
        skinner.skin(instance.animator.world, positions, normals, instance.animator.weights)
        for (p, _), want in zip(stream.read(instance), positions, strict=True):
            assert np.linalg.norm(p - want, axis=1).max() < 1e-4 * size
    stream.release()


def crowd_app(tmp_path, asset, count: int) -> tuple[App, list]:
    """A headless App (numpy skinning) with ``count`` instances of ``asset`` in a row."""
    path = tmp_path / "hero.snw"
    write_asset(path, asset)
    app = App([RenderPlugin(96, 64, headless=True), AnimPlugin(skinning="cpu")],
              headless=True, fixed_dt=DT)
    spawn_camera(app, Camera3D(), position=(0, 2, 8), target=(0, 1, 0))
    return app, [spawn_asset(app, path, position=(k, 0, 0)) for k in range(count)]


def test_a_crowd_plays_a_graph_in_an_app(tmp_path, asset) -> None:
    app, heroes = crowd_app(tmp_path, asset, 4)
    root = asset.nodes.names[2]
    first = asset.clips[0].name
    graph = graph_for(asset, root_motion=RootMotion(root, yaw=False),
                      events={first: {"step": 0.1}})
    player = GraphPlayer.in_app(app, graph, heroes)
    player.set("speed", 0.0)  # only the first clip: its events are sent
    sword = app.spawn(Transform())
    hand = asset.nodes.names[-1]
    attach(heroes[0], sword, hand, position=(0, 0.1, 0))
    heard: list[AnimEvent] = []

    def footsteps(app: App) -> None:  # a game system reading the events
        heard.extend(app.read(AnimEvent))

    app.add_system(footsteps, Stage.ANIMATION, order=Order.LATE)
    moved = np.zeros((4, 3))
    duration = asset.clips[0].duration
    frames = 75
    for _ in range(frames):
        app.update()
        moved += player.root_delta[:, :3]
    start = np.array([[k, 0, 0] for k in range(4)], float)
    positions = np.array([h.transform.position for h in heroes])
    np.testing.assert_allclose(positions, start + moved, atol=1e-4)
    assert np.abs(moved[:, [0, 2]]).max() > 1e-3 and np.abs(moved[:, 1]).max() == 0
    # each character crosses 0.1 s once per loop of the first clip, in the blend space (at
    # its own rate: the speed picks it alone) and in the additive layer (1.7 times as fast)
    loops = sum(int(np.floor((rate * frames * DT - 0.1) / duration)) + 1 for rate in (1, 1.7))
    assert sum(e.count for e in heard) == 4 * loops
    assert {(e.name, e.clip) for e in heard} == {("step", first)}
    # the sword is at the hand, times its offset, in the world (drawn without the render's
    # step interpolation, which shows values written after UPDATE a step late)
    app.resource(Transforms).interpolate = False
    app.update()
    offset = np.eye(4)
    offset[1, 3] = 0.1
    want = heroes[0].transform.world @ heroes[0].animator.world[asset.nodes.names.index(hand)] \
        @ offset
    with app.use_world():
        import esper

        got = esper.component_for_entity(sword, Transform).world
    # (the synthetic clips scale bones unevenly: a sheared node is followed in place only)
    np.testing.assert_allclose(got[:3, 3], want[:3, 3], atol=1e-5)
    app.shutdown()


def test_a_despawned_character_leaves_its_player_and_ik(tmp_path, asset) -> None:
    app, heroes = crowd_app(tmp_path, asset, 3)
    first = asset.clips[0].name
    player = GraphPlayer.in_app(app, graph_for(asset, events={first: {"step": 0.1}}), heroes)
    chain = chain_of_three(asset.nodes)
    leg = TwoBoneIK([h.animator for h in heroes], *chain, batch=app.resource(PoseBatch))
    leg.target[:] = [0.0, 0.5, 0.3]
    for _ in range(4):
        app.update()
    heroes[1].despawn()
    heard = []
    for _ in range(30):
        app.update()
        heard += player.events
        assert not any(e.index == 1 for e in player.events)
    assert {e.index for e in heard} == {0, 2}
    # the others are posed as a crowd that never lost anyone would be
    batch = PoseBatch(compute_world=True)
    twins = [Animator.for_asset(asset) for _ in range(2)]
    solo = GraphPlayer(graph_for(asset, events={first: {"step": 0.1}}), twins, batch=batch)
    TwoBoneIK(twins, *chain, batch=batch).target[:] = [0.0, 0.5, 0.3]
    for _ in range(34):
        solo.advance(DT)
    for hero, twin in zip((heroes[0], heroes[2]), twins, strict=True):
        np.testing.assert_allclose(hero.animator.world, twin.world, atol=1e-5)
    app.shutdown()
