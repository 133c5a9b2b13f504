"""Hot reload of ``.snw`` assets in a watching App: a changed file is read again and its
instances made again from it, their roots where they were (what the game attached under a node
moved to the new node), an animator on with its clip and time; a broken file keeps the old
asset with one error line."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from sinewy.anim import Animator, AnimPlugin, PoseBatch, spawn_asset
from sinewy.anim.attach import attach
from sinewy.anim.graph import BlendSpace1D, Graph
from sinewy.anim.ik import AimIK
from sinewy.anim.player import GraphPlayer
from sinewy.core.app import App, Order, Stage
from sinewy.core.assets import Asset, write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.watch import Watcher, poll_watched
from sinewy.render import Camera3D, RenderPlugin, Transform, spawn_camera
from sinewy.render.submesh import Submesh

pytestmark = pytest.mark.gl

DT = 1 / 30


def watching_app(folder: Path) -> App:
    app = App([RenderPlugin(64, 48, headless=True), AnimPlugin(skinning="cpu")],
              headless=True, fixed_dt=DT, game_dir=folder)
    app.insert_resource(Watcher(interval=0.0))  # what sinewy run --watch does, every frame
    app.add_system(poll_watched, Stage.INPUT, order=Order.FIRST)
    spawn_camera(app, Camera3D(far=100.0), position=(0.0, 3.0, 9.0), target=(0.0, 1.0, 0.0))
    return app


def replace(path: Path, asset: Asset | bytes, step: int) -> None:
    """Write ``path`` as an editor or a converter does: a new file moved over, a new time."""
    part = path.with_name(path.name + ".part")
    if isinstance(asset, bytes):
        part.write_bytes(asset)
    else:
        write_asset(part, asset)
    os.utime(part, ns=(step * 10**9, step * 10**9))
    os.replace(part, path)


def static(asset: Asset) -> Asset:
    return Asset(asset.nodes, asset.meshes, [], [], dict(asset.metadata))


def drawn_vertex_counts(app: App) -> list[int]:
    return sorted(submesh.mesh.vertex_count for _, submesh in app.query(Submesh))


def vertex_counts(*assets: Asset) -> list[int]:
    """What the instances of ``assets`` draw: a submesh per part of each mesh."""
    return sorted(mesh.vertex_count for asset in assets for mesh in asset.meshes
                  for _ in mesh.submeshes)


def test_a_changed_asset_respawns_in_place_and_a_broken_one_is_kept(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    old = synthetic_asset(vertices=200, bones=8, keys=300, clips=2, seed=4)
    new = synthetic_asset(vertices=300, bones=8, keys=600, clips=2, seed=5)
    replace(tmp_path / "hero.snw", old, 1)
    replace(tmp_path / "rock.snw", static(old), 1)
    app = watching_app(tmp_path)
    hero = spawn_asset(app, "hero.snw", position=(1, 0, 0), clip="clip_1", time=0.1)
    rock = spawn_asset(app, "rock.snw", position=(-2, 0, 3))
    sword = Transform((0, 1, 0))
    app.get(rock.nodes["body"], Transform).add_child(sword)
    sword_entity = app.spawn(sword)
    hand = app.spawn(Transform())
    attach(hero, hand, "bone_003")  # in the root's frame: at the node's model-space place
    for _ in range(4):
        app.update()
    assert drawn_vertex_counts(app) == vertex_counts(old, old)
    hero_root, animator, time = app.get(hero.root, Transform), hero.animator, hero.animator.time

    replace(tmp_path / "hero.snw", new, 2)
    replace(tmp_path / "rock.snw", static(new), 2)
    app.update()
    assert drawn_vertex_counts(app) == vertex_counts(new, new)  # the new meshes are drawn
    assert np.array_equal(rock.loaded.asset.meshes[0].positions, new.meshes[0].positions)
    assert app.get(hero.root, Transform) is hero_root  # the roots stay where they are
    np.testing.assert_allclose(hero_root.world[:3, 3], (1, 0, 0))
    np.testing.assert_allclose(app.get(rock.root, Transform).world[:3, 3], (-2, 0, 3))
    assert hero.animator is not animator and hero.animator.clip.name == "clip_1"
    assert hero.animator.duration == pytest.approx(new.clips[1].duration)  # 0.9 s, was 0.43
    assert hero.animator.time == pytest.approx((time + DT) % new.clips[1].duration)
    assert sword.parent is app.get(rock.nodes["body"], Transform)  # under the new node
    bone = new.nodes.names.index("bone_003")  # the hand is where that node is posed now
    np.testing.assert_allclose(app.get(hand, Transform).position,
                               hero.animator.world[bone][:3, 3], atol=1e-5)
    assert app.get(sword_entity, Transform) is sword

    replace(tmp_path / "hero.snw", b"SNW? no, a half-written file", 3)
    for _ in range(3):
        app.update()
    assert drawn_vertex_counts(app) == vertex_counts(new, new)
    assert hero.animator.clip.name == "clip_1"
    errors = app.resource(Watcher).errors
    assert len(errors) == 1 and "hero.snw: not reloaded, kept the previous one" in errors[0]
    assert capsys.readouterr().err.count("not reloaded") == 1
    app.shutdown()


def test_a_clip_gone_from_the_file_leaves_the_rest_pose(tmp_path: Path) -> None:
    old = synthetic_asset(vertices=200, bones=8, keys=300, clips=2, seed=4)
    replace(tmp_path / "hero.snw", old, 1)
    app = watching_app(tmp_path)
    hero = spawn_asset(app, "hero.snw", clip="clip_1", speed=0.5)
    app.update()
    fewer = synthetic_asset(vertices=200, bones=8, keys=300, clips=1, seed=4)
    replace(tmp_path / "hero.snw", fewer, 2)
    app.update()
    assert hero.animator.clip is None and hero.animator.speed == 0.5
    assert [clip.name for clip in hero.animator.clips] == ["clip_0"]
    app.shutdown()


def test_a_graph_and_ik_play_on_the_reloaded_characters_from_their_clocks(tmp_path: Path) -> None:
    old = synthetic_asset(vertices=200, bones=8, keys=300, clips=2, seed=4)
    replace(tmp_path / "hero.snw", old, 1)
    app = watching_app(tmp_path)
    crowd = [spawn_asset(app, "hero.snw", position=(k, 0, 0)) for k in range(2)]
    graph = Graph(BlendSpace1D("speed", [(0.0, "clip_0"), (1.0, "clip_1")]),
                  parameters={"speed": 0.5})
    player = GraphPlayer.in_app(app, graph, crowd)
    player.set("speed", 0.25, 1)
    child = next(i for i, parent in enumerate(old.nodes.parents) if parent > 1)
    chain = [old.nodes.names[old.nodes.parents[child]], old.nodes.names[child]]
    look = AimIK([instance.animator for instance in crowd], chain, batch=player.batch)
    for _ in range(4):
        app.update()
    times = player.times.copy()
    new = synthetic_asset(vertices=300, bones=8, keys=600, clips=2, seed=4)  # the same bones
    assert new.nodes.names == old.nodes.names
    replace(tmp_path / "hero.snw", new, 2)
    app.update()
    assert player.animators == [instance.animator for instance in crowd] == look.animators
    assert [clip.duration for clip in player._clips] == pytest.approx(
        [clip.duration for clip in new.clips])  # the new file's clips: 0.9 s, were 0.43
    assert player.parameters["speed"].tolist() == [0.5, 0.25]
    # as a player made on the new file would go on from the same clocks, outside any App
    alone = GraphPlayer(graph, [Animator.for_asset(new) for _ in crowd], batch=PoseBatch())
    alone.set("speed", 0.25, 1)
    AimIK(alone.animators, chain, batch=alone.batch)
    alone.times[:] = times
    alone.advance(DT)
    np.testing.assert_allclose(player.times, alone.times, atol=1e-9)
    for instance, animator in zip(crowd, alone.animators, strict=True):
        np.testing.assert_allclose(instance.animator.pose.rotation, animator.pose.rotation,
                                   atol=1e-6)
    rest = np.asarray(new.nodes.rotation, np.float32)
    assert not np.allclose(crowd[0].animator.pose.rotation, rest, atol=1e-3)  # graph-posed
    app.shutdown()
