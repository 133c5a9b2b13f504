"""render's ``spawn_asset`` for static assets, with no anim plugin: the node hierarchy, extra
components on the root, one path lookup per spawn, the whole asset scoped by ``DespawnOnExit``
over many frames, and animated assets sent to sinewy-anim."""

from __future__ import annotations

import enum
from pathlib import Path

import numpy as np
import pytest
import sinewy.core.app as core_app
from sinewy.core import App, DespawnOnExit, Stage
from sinewy.core.assets import Asset, write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.render import Camera3D, RenderPlugin, SpawnError, Transform, spawn_asset, spawn_camera
from sinewy.render.submesh import Submesh

pytestmark = pytest.mark.gl


class Level(enum.Enum):
    ONE = enum.auto()
    TWO = enum.auto()


class Prop:
    """A game's tag."""


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("static")
    skinned = synthetic_asset(vertices=120, bones=6, keys=40, clips=1, seed=9)
    static = Asset(skinned.nodes, skinned.meshes, [], [], dict(skinned.metadata))
    paths = {"skinned": folder / "skinned.snw", "static": folder / "static.snw"}
    write_asset(paths["skinned"], skinned)
    write_asset(paths["static"], static)
    return paths


def test_a_static_asset_with_components_goes_with_its_state(files, monkeypatch) -> None:
    looked: list[str] = []
    find = core_app.find_file
    monkeypatch.setattr(core_app, "find_file",
                        lambda path, **kw: looked.append(str(path)) or find(path, **kw))
    app = App([RenderPlugin(64, 48, headless=True)], headless=True, game_dir=files["static"].parent)
    spawn_camera(app, Camera3D(), position=(0, 2, 8), target=(0, 0, 0))
    app.init_state(Level.ONE)
    spawned = []

    def populate(app: App) -> None:
        spawned.append(spawn_asset(app, "static.snw", position=(len(spawned), 0, 0),
                                   components=(DespawnOnExit(Level.ONE), Prop())))

    app.add_system(populate, Stage.STARTUP)
    app.add_system(lambda app: app.time.frame == 5 and app.set_state(Level.TWO), Stage.UPDATE)
    app.update()
    prop = spawned[0]
    assert [p for p in looked if p.endswith(".snw")] == ["static.snw"]  # found once
    asset = prop.loaded.asset
    assert app.single(Prop)[0] == prop.root and app.get(prop.root, Transform) is prop.transform
    assert set(prop.nodes) == set(asset.nodes.names)
    submeshes = [e for e, _ in app.query(Submesh)]
    assert len(submeshes) == sum(len(m.submeshes) for m in asset.meshes)
    for index, name in enumerate(asset.nodes.names):  # parented as in the file
        transform = app.get(prop.nodes[name], Transform)
        parent = int(asset.nodes.parents[index])
        expected = prop.transform if parent < 0 else app.get(
            prop.nodes[asset.nodes.names[parent]], Transform)
        assert transform.parent is expected
        np.testing.assert_allclose(transform.position, asset.nodes.translation[index])
    everything = set(prop.entities)
    for _ in range(4):
        app.update()
        assert everything <= set(app.entities())
    app.update()  # Level.TWO: the root's DespawnOnExit takes the whole asset
    app.update()
    assert not everything & set(app.entities())
    assert not app.query(Submesh) and app.single(Prop, None) is None
    app.shutdown()


def test_an_animated_asset_is_sinewy_anims(files) -> None:
    app = App([RenderPlugin(64, 48, headless=True)], headless=True)
    with pytest.raises(SpawnError, match=r"animated.*sinewy\.anim\.spawn_asset"):
        spawn_asset(app, files["skinned"])
    assert not app.entities()
