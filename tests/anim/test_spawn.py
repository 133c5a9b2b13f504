"""``spawn_asset`` in a rendering App: the entities it makes (node hierarchy, submeshes, the
Animator), one load and one upload per asset for any number of instances, paths found beside
the calling module with an error that says where it looked, nothing read back in the frame
loop, and the same frames from the GPU and the numpy skinning paths while characters come and
go."""

from __future__ import annotations

from pathlib import Path

import esper
import moderngl
import numpy as np
import pytest
from sinewy.anim import Animator, AnimPlugin, mesh_positions, spawn_asset
from sinewy.anim import gpu as gpu_module
from sinewy.anim.drawing import SkinnedDrawing
from sinewy.anim.stream import CpuSkinning, SkinnedMeshes
from sinewy.core.app import App, Stage
from sinewy.core.assets import Asset, write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.paths import MissingFileError
from sinewy.fbx.convert import convert_file
from sinewy.render import Camera3D, Renderer, RenderPlugin, Transform, spawn_camera
from sinewy.render.assets import AssetServer
from sinewy.render.submesh import Submesh

pytestmark = pytest.mark.gl


def make_app(skinning: str = "gpu", size: tuple[int, int] = (160, 120), *,
             camera: bool = True) -> App:
    app = App([RenderPlugin(*size, headless=True), AnimPlugin(skinning=skinning)],
              headless=True, fixed_dt=1 / 30)
    if camera:
        spawn_camera(app, Camera3D(far=100.0), position=(0.0, 3.0, 9.0), target=(0.0, 1.0, 0.0))
    return app


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("spawn")
    skinned = synthetic_asset(vertices=200, bones=8, keys=300, clips=2, seed=4)
    static = Asset(skinned.nodes, skinned.meshes, [], [], dict(skinned.metadata))
    paths = {"skinned": folder / "skinned.snw", "static": folder / "static.snw"}
    write_asset(paths["skinned"], skinned)
    write_asset(paths["static"], static)
    return paths


@pytest.fixture(scope="module")
def kenney(fbx_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("kenney") / "kenney.snw"
    convert_file(fbx_dir / "ufbx" / "maya_kenney_character_7700_binary.fbx", out)
    return out


def test_an_animated_asset_is_a_root_with_an_animator_and_submeshes(files) -> None:
    app = make_app()
    hero = spawn_asset(app, files["skinned"], position=(1, 2, 3), clip="clip_1", time=0.1)
    asset = hero.loaded.asset
    assert isinstance(hero.animator, Animator) and hero.animator.clip is asset.clips[1]
    with app.use_world():
        assert esper.component_for_entity(hero.root, Animator) is hero.animator
        meshes = esper.component_for_entity(hero.root, SkinnedMeshes)
        submeshes = [esper.component_for_entity(e, Submesh) for e in hero.entities[1:]]
        parents = [esper.component_for_entity(e, Transform).parent for e in hero.entities[1:]]
    assert meshes.animator is hero.animator and len(meshes.slots) == len(asset.meshes)
    assert [s.part for s in submeshes] == list(range(len(asset.meshes[0].submeshes)))
    assert all(s.vertices is meshes.slots[0] for s in submeshes)
    assert all(p is hero.transform for p in parents)
    app.update()
    hand = asset.nodes.names[5]
    want = hero.transform.world @ hero.animator.world[5]
    np.testing.assert_allclose(hero.node_world(hand), want, atol=1e-6)
    np.testing.assert_allclose(hero.transform.world[:3, 3], (1, 2, 3), atol=1e-6)
    with pytest.raises(KeyError, match="no node 'tail'"):
        hero.node_world("tail")
    app.shutdown()


def test_a_static_asset_is_its_node_hierarchy(files) -> None:
    app = make_app()
    prop = spawn_asset(app, files["static"], position=(0, 1, 0))
    asset = prop.loaded.asset
    assert prop.animator is None
    assert set(prop.nodes) == set(asset.nodes.names)
    with app.use_world():
        for index, name in enumerate(asset.nodes.names):
            transform = esper.component_for_entity(prop.nodes[name], Transform)
            np.testing.assert_allclose(transform.position, asset.nodes.translation[index])
            parent = int(asset.nodes.parents[index])
            expected = prop.transform if parent < 0 else esper.component_for_entity(
                prop.nodes[asset.nodes.names[parent]], Transform)
            assert transform.parent is expected
    app.update()
    rest = Animator(asset.nodes).world
    mesh_node = asset.nodes.names[asset.meshes[0].node]
    np.testing.assert_allclose(prop.node_world(mesh_node),
                               prop.transform.world @ rest[asset.meshes[0].node], atol=1e-5)
    with pytest.raises(Exception, match="has no clips"):
        spawn_asset(app, files["static"], clip=0)
    app.shutdown()


def test_instances_share_one_load_and_one_upload(files, monkeypatch) -> None:
    packed = []
    original = gpu_module.pack_stream
    monkeypatch.setattr(gpu_module, "pack_stream",
                        lambda loaded, index: packed.append(index) or original(loaded, index))
    app = make_app()
    first = spawn_asset(app, files["skinned"])
    app.update()
    for k in range(4):
        spawn_asset(app, files["skinned"], position=(k, 0, 0), clip=k % 2)
        app.update()
    assert len(app.resource(AssetServer)) == 1
    second = spawn_asset(app, files["skinned"])
    assert second.loaded is first.loaded
    with app.use_world():
        drawn = {id(esper.component_for_entity(e, Submesh).mesh)
                 for instance in (first, second) for e in instance.entities[1:]}
    assert len(drawn) == 1  # one MeshData (one index buffer) for every instance
    app.update()
    assert packed == [0]  # one mesh, packed and uploaded once for six instances
    app.shutdown()


def test_paths_resolve_in_the_games_folder(files, tmp_path: Path, monkeypatch) -> None:
    game = tmp_path / "game"
    game.mkdir()
    (game / "hero.snw").write_bytes(files["skinned"].read_bytes())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    app = App([RenderPlugin(32, 24, headless=True), AnimPlugin()], headless=True, game_dir=game)
    app.insert_resource(AssetServer(folders=[tmp_path / "art"]))
    hero = spawn_asset(app, "hero.snw")
    assert hero.loaded.path == (game / "hero.snw").resolve()
    with pytest.raises(MissingFileError) as error:
        spawn_asset(app, "missing.snw")
    assert str(error.value) == (f"asset 'missing.snw' not found; looked for "
                                f"{tmp_path / 'art' / 'missing.snw'}, {game / 'missing.snw'}")


def render_frames(path: Path, skinning: str, frames: int, events: dict) -> list[np.ndarray]:
    """Frames of a small crowd: ``events`` maps a frame to what happens before it."""
    app = make_app(skinning, (128, 96), camera=False)
    spawn_camera(app, Camera3D(clear_color=(0.1, 0.1, 0.15, 1.0), far=100.0),
                 position=(0.0, 3.0, 9.0), target=(0.0, 1.6, 0.0))
    live = [spawn_asset(app, path, position=(x, 0, 0), clip=0, time=0.1 * k)
            for k, x in enumerate((-2.0, 0.0))]
    shots = []
    for frame in range(frames):
        for action in events.get(frame, ()):
            if action == "add":
                live.append(spawn_asset(app, path, position=(2.0, 0, 0), clip=0, time=0.3))
            elif action == "remove":
                live.pop(0).despawn()
            elif action == "switch":
                live[0].animator.play(None, crossfade=0.2)
        app.update()
        shots.append(app.resource(Renderer).read().astype(np.int16))
    app.shutdown()
    return shots


def test_gpu_and_numpy_skinning_draw_the_same_crowd(kenney: Path) -> None:
    events = {2: ["add"], 4: ["switch"], 6: ["remove"], 7: ["add"]}
    gpu = render_frames(kenney, "gpu", 9, events)
    cpu = render_frames(kenney, "cpu", 9, events)
    background = np.array([0.1, 0.1, 0.15]) * 255
    for frame, (a, b) in enumerate(zip(gpu, cpu, strict=True)):
        drawn = np.abs(a - background).max(axis=2) > 12
        # the characters are on screen (in their grey 'skin' material, two or three of them)
        assert drawn.mean() > 0.02, (frame, drawn.mean())
        assert np.abs(a - b).mean() < 0.5, (frame, np.abs(a - b).mean())
    assert np.abs(gpu[1] - gpu[0]).mean() > 0.05  # they move
    assert np.abs(gpu[3] - gpu[1]).mean() > 0.05  # a third one came


def test_the_frame_loop_reads_nothing_back(files, monkeypatch) -> None:
    app = make_app()
    for k in range(3):
        spawn_asset(app, files["skinned"], position=(k, 0, 0), clip=0)
    app.update()

    def refuse(*args, **kwargs):
        raise AssertionError("read back from the GPU in the frame loop")

    writes = []
    original_write = moderngl.Buffer.write
    monkeypatch.setattr(moderngl.Buffer, "read", refuse)
    monkeypatch.setattr(moderngl.Texture, "read", refuse)
    monkeypatch.setattr(moderngl.Buffer, "write",
                        lambda self, *a, **k: writes.append(self.size) or original_write(
                            self, *a, **k))
    for _ in range(4):
        app.update()
    per_frame = len(writes) / 4
    for k in range(5):
        spawn_asset(app, files["skinned"], position=(k, 1, 0), clip=1)
    app.update()
    writes.clear()
    for _ in range(4):
        app.update()
    # local matrices, model matrices, draw commands, the Lighting block (lights, shadows)
    assert len(writes) / 4 == per_frame == 4
    monkeypatch.undo()
    app.shutdown()


def test_cpu_stream_matches_mesh_positions(files) -> None:
    app = make_app("cpu")
    hero = spawn_asset(app, files["skinned"], clip=1, time=0.2)
    app.update()
    stream = app.resource(SkinnedDrawing).stream
    with app.resource(Renderer).context.use():
        (positions, _normals), = stream.read(hero_meshes(app, hero))
    np.testing.assert_allclose(positions, mesh_positions(hero.loaded.asset,
                                                         hero.animator.world)[0], atol=1e-5)
    app.shutdown()


def hero_meshes(app: App, hero) -> SkinnedMeshes:
    with app.use_world():
        return esper.component_for_entity(hero.root, SkinnedMeshes)


def test_a_context_without_compute_shaders_skins_with_numpy(files, monkeypatch) -> None:
    """GPU skinning asked for, but the context is OpenGL 4.1 (macOS's, say): one warning, and
    the numpy path draws the same vertices."""
    app = make_app("gpu")
    app.add_system(lambda app: monkeypatch.setattr(app.resource(Renderer).context.ctx,
                                                   "version_code", 410), Stage.STARTUP)
    hero = spawn_asset(app, files["skinned"], clip=1, time=0.2)
    with pytest.warns(RuntimeWarning, match=r"context is 4\.1, compute shaders need 4\.3"):
        app.update()
    stream = app.resource(SkinnedDrawing).stream
    assert isinstance(stream, CpuSkinning)
    app.update()
    with app.resource(Renderer).context.use():
        (positions, _normals), = stream.read(hero_meshes(app, hero))
    np.testing.assert_allclose(positions, mesh_positions(hero.loaded.asset,
                                                         hero.animator.world)[0], atol=1e-5)
    app.shutdown()


def test_a_nan_speed_is_an_error_and_an_unknown_node_lists_the_names() -> None:
    from sinewy.render.spawn import unknown_node

    asset = synthetic_asset(vertices=40, bones=3, keys=20, clips=1, seed=2)
    animator = Animator.for_asset(asset, 0, speed=2.0)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match=rf"Animator: speed {bad!r}: expected a finite"):
            animator.speed = bad
    assert animator.speed == 2.0
    with pytest.raises(ValueError, match="Animator: speed nan"):
        Animator.for_asset(asset, 0, speed=float("nan"))
    names = [f"bone_{k}" for k in range(70)]
    message = unknown_node("hero.snw", "bone_7x", names)
    assert message.startswith("hero.snw: no node 'bone_7x' (did you mean 'bone_7'")
    assert "its 70 nodes: bone_0, bone_1, " in message and "bone_63, and 6 more)" in message
    assert "more" not in unknown_node("hero.snw", "x", names[:9]) and "bone_8" in unknown_node(
        "hero.snw", "x", names[:9])
