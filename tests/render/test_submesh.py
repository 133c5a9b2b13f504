"""Submesh drawing (multi-draw-indirect from static or streamed vertex buffers), the asset
server, and compute shaders' error messages."""

from __future__ import annotations

from pathlib import Path

import moderngl
import numpy as np
import pytest
from sinewy.core.app import App
from sinewy.core.assets import Asset, write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.paths import MissingFileError
from sinewy.render import (
    Camera3D,
    GameObject,
    Material,
    Model,
    Renderer,
    RenderPlugin,
    Transform,
    spawn_camera,
)
from sinewy.render.assets import AssetServer
from sinewy.render.shader import ComputeShader, ShaderError
from sinewy.render.submesh import MeshData, Submesh, VertexSlot, vertex_stream

pytestmark = pytest.mark.gl


def cube_mesh() -> tuple[MeshData, Model]:
    """The render cube as an asset mesh with two parts (faces 0-2, faces 3-5)."""
    model = Model.cube(1.0)
    asset = synthetic_asset(vertices=16, bones=2, keys=10, clips=1)
    mesh = asset.meshes[0]
    mesh.positions = model.vertices[:, 0:3].copy()
    mesh.normals = model.vertices[:, 3:6].copy()
    mesh.uvs = model.vertices[:, 6:8].copy()
    mesh.indices = model.indices.copy()
    mesh.submeshes = np.array([[0, 18, 0], [18, 18, 1]], np.int32)
    mesh.geometry_to_node = np.eye(4, dtype=np.float32)
    return MeshData(mesh), model


def frame(setup, size=(96, 72)) -> np.ndarray:
    app = App([RenderPlugin(*size, headless=True)], headless=True)
    spawn_camera(app, Camera3D(clear_color=(0, 0, 0, 1)), position=(2.5, 2.0, 3.5),
                 target=(0, 0, 0))
    setup(app)
    app.update()
    shot = app.resource(Renderer).read().astype(np.int16)
    app.shutdown()
    return shot


def test_submeshes_draw_like_the_model() -> None:
    mesh, model = cube_mesh()
    red, blue = Material(color=(1, 0.2, 0.2)), Material(color=(0.2, 0.3, 1))
    positions = [(-1.2, 0, 0), (1.2, 0, 0), (0, 0, -1.5)]

    def as_models(app: App) -> None:
        for position in positions:
            GameObject(app, model, red, position=position)

    def as_submeshes(app: App) -> None:
        for position in positions:
            for part in (0, 1):
                app.spawn(Transform(position), Submesh(mesh, part, red))

    want, got = frame(as_models), frame(as_submeshes)
    assert (want > 20).any(axis=2).mean() > 0.1
    assert np.abs(want - got).mean() < 0.3, np.abs(want - got).mean()

    def two_materials(app: App) -> None:
        app.spawn(Transform(), Submesh(mesh, 0, red))
        app.spawn(Transform(), Submesh(mesh, 1, blue))

    shot = frame(two_materials)
    reds = (shot[..., 0] > shot[..., 2] + 40).mean()
    blues = (shot[..., 2] > shot[..., 0] + 40).mean()
    assert reds > 0.02 and blues > 0.02, (reds, blues)


class Stream:
    """A vertex source of two copies of the cube: the second moved up by 1.5."""

    generation = 1

    def __init__(self, mesh: MeshData) -> None:
        one = mesh.static_vertices()
        two = one.copy()
        two[:, 1] += 1.5
        self.data = np.concatenate([one, two])
        self.buffers: dict[int, moderngl.Buffer] = {}

    def vertex_buffer(self, ctx: moderngl.Context) -> moderngl.Buffer:
        if id(ctx) not in self.buffers:
            self.buffers[id(ctx)] = ctx.buffer(self.data.tobytes())
        return self.buffers[id(ctx)]


def test_slots_draw_their_own_copy_of_the_vertices() -> None:
    mesh, model = cube_mesh()
    white = Material()

    def reference(app: App) -> None:
        GameObject(app, model, white, position=(-1, 0, 0))
        GameObject(app, model, white, position=(1, 1.5, 0))

    def slots(app: App) -> None:
        stream = Stream(mesh)
        for x, base in ((-1, 0), (1, mesh.vertex_count)):
            for part in (0, 1):
                app.spawn(Transform((x, 0, 0)),
                          Submesh(mesh, part, white, VertexSlot(stream, base)))

    want, got = frame(reference), frame(slots)
    assert np.abs(want - got).mean() < 0.3, np.abs(want - got).mean()


def test_submesh_arguments_are_checked() -> None:
    mesh, model = cube_mesh()
    with pytest.raises(ValueError, match=r"part = 2: mesh 'body' has parts 0..1"):
        Submesh(mesh, 2)
    with pytest.raises(TypeError, match="expected a MeshData"):
        Submesh(model)
    with pytest.raises(TypeError, match="expected a Material"):
        Submesh(mesh, 0, "red")


def test_static_vertices_are_placed_by_the_geometric_transform() -> None:
    asset = synthetic_asset(vertices=30, bones=2, keys=10, clips=1)
    mesh = asset.meshes[0]
    place = np.diag([2.0, 1.0, 1.0, 1.0]).astype(np.float32)
    place[:3, 3] = (0, 0, 5)
    mesh.geometry_to_node = place
    mesh.normals = np.tile(np.float32([1, 1, 0]) / np.sqrt(2), (mesh.vertex_count, 1))
    stream = MeshData(mesh).static_vertices()
    np.testing.assert_allclose(stream[:, 0:3], mesh.positions * (2, 1, 1) + (0, 0, 5),
                               atol=1e-6)
    # normals by the inverse transpose: (1, 1, 0) under x-scale 2 leans towards y
    np.testing.assert_allclose(stream[0, 4:7], np.array([0.5, 1, 0]) / np.sqrt(1.25),
                               atol=1e-6)
    np.testing.assert_allclose(stream[:, [3, 7]], mesh.uvs)
    assert np.array_equal(vertex_stream(mesh.positions, mesh.normals, mesh.uvs)[:, 3],
                          mesh.uvs[:, 0])


def test_the_asset_server_loads_each_file_once(tmp_path: Path, monkeypatch) -> None:
    asset = synthetic_asset(vertices=30, bones=2, keys=10, clips=1)
    (tmp_path / "art").mkdir()
    write_asset(tmp_path / "art" / "hero.snw", asset)
    write_asset(tmp_path / "static.snw", Asset(asset.nodes, asset.meshes))
    monkeypatch.chdir(tmp_path)
    server = AssetServer(folders=[tmp_path / "art"])
    first = server.load("hero.snw")
    assert server.load(tmp_path / "art" / "hero.snw") is first
    assert server.load("art/hero.snw") is first  # the working directory, the same file
    assert server.load("static.snw") is not first and len(server) == 2
    assert [m.vertex_count for m in first.meshes] == [m.vertex_count for m in asset.meshes]
    with pytest.raises(MissingFileError) as error:
        server.load("villain.snw")
    assert str(error.value) == (f"asset 'villain.snw' not found; looked for "
                                f"{tmp_path / 'art' / 'villain.snw'}, {tmp_path / 'villain.snw'}")
    with pytest.raises(MissingFileError, match=r"looked for /nowhere/x\.snw$"):
        server.load("/nowhere/x.snw")
    (tmp_path / "folder.snw").mkdir()
    with pytest.raises(MissingFileError):
        server.load("folder.snw")


def test_compute_shader_errors_name_the_file_and_line(gl) -> None:
    source = "#version 430\nlayout(local_size_x = 1) in;\n\nvoid main() {\n    oops;\n}\n"
    shader = ComputeShader("my/pass.comp", source, {"WIDTH": 4, "HEIGHT": 2})
    with pytest.raises(ShaderError) as error:
        shader.program(gl)
    message = str(error.value)
    assert "cannot compile my/pass.comp" in message
    assert "my/pass.comp:5:" in message and "5 | oops;" in message
    good = ComputeShader("ok.comp", "#version 430\nlayout(local_size_x = 1) in;\n"
                         "layout(std430, binding = 0) buffer B { uint v[]; };\n"
                         "void main() { v[0] = uint(WIDTH); }\n", {"WIDTH": 7})
    buffer = gl.buffer(reserve=4)
    buffer.bind_to_storage_buffer(0)
    good.program(gl).run()
    assert np.frombuffer(buffer.read(), np.uint32)[0] == 7
    with pytest.raises(ShaderError, match="starts with its #version line"):
        ComputeShader("bad.comp", "void main() {}")
