"""The isolated ufbx adapter: crash patterns of ufbx 0.0.5, bad input, the raw scene contract."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fbx_playback import posed_corners, world_matrices
from sinewy.fbx.adapter import extract, read_info, read_scene
from sinewy.fbx.diagnose import diagnose
from sinewy.fbx.errors import FbxError
from sinewy.offline.errors import ConvertError
from sinewy.offline.scene import RawScene
from sinewy.offline.worker import IsolatedWorker, run_isolated

KENNEY = "ufbx/maya_kenney_character_7700_binary.fbx"


@pytest.fixture(scope="module")
def worker() -> IsolatedWorker:
    with IsolatedWorker() as w:
        yield w


# ufbx.md pattern 1 (borrowed list items) and 2 (buffer export drops a reference), raw.
RAW_PATTERNS = {
    "borrowed list item": "m = s.meshes[0]; m = s.meshes[0]; m.name",
    "buffer export twice": ("import numpy as np; m = s.meshes[0]; np.array(m.vertices); "
                            "np.array(m.vertices); np.array(m.vertices); import gc; gc.collect()"),
}

# The same accesses through the adapter's helpers (pinned elements and lists, copies).
SAFE_PATTERNS = """
import gc
import numpy as np
from sinewy.fbx.adapter.binding import array, items, load
s = load(path)
m = items(s.meshes)[0]
m = items(s.meshes)[0]
assert m.name == ''
a = array(m.vertices, np.float64, 3)
b = array(m.vertices, np.float64, 3)
c = array(m.vertices, np.float64, 3)
assert a.shape == (804, 3) and (a == b).all() and (b == c).all()
for _ in range(3):
    nodes = items(s.nodes)
    assert len(nodes) == 61 and all(n.name is not None for n in nodes)
gc.collect()
"""


@pytest.mark.parametrize("name", list(RAW_PATTERNS))
def test_raw_crash_patterns_become_a_clean_error(fbx_dir: Path, name: str) -> None:
    code = f"import ufbx; s = ufbx.load_file({str(fbx_dir / KENNEY)!r}); {RAW_PATTERNS[name]}"
    with pytest.raises(ConvertError, match=r"^pattern: reader crashed \(signal 11, SIGSEGV\)$"):
        run_isolated(exec, code, {}, label="pattern")


def test_adapter_survives_the_crash_patterns(fbx_dir: Path) -> None:
    run_isolated(exec, SAFE_PATTERNS, {"path": str(fbx_dir / KENNEY)}, label="safe")


def test_worker_restarts_after_a_crash(fbx_dir: Path) -> None:
    with IsolatedWorker() as w:
        with pytest.raises(ConvertError, match="signal 6"):
            w.call(exec, "import os; os.abort()", {}, label="abort")
        raw = w.call(extract, str(fbx_dir / KENNEY), label="kenney")
        assert w.starts == 2 and len(raw.meshes) == 1


def test_timeout_kills_the_reader() -> None:
    with pytest.raises(ConvertError, match=r"^slow: reader timed out after 0.5 s$"):
        run_isolated(exec, "import time; time.sleep(30)", {}, label="slow", timeout=0.5)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FbxError, match=r"nope\.fbx: no such file$"):
        read_scene(tmp_path / "nope.fbx")


@pytest.mark.parametrize(("content", "expected"), [
    (b"", "offset 0: expected 'Kaydara FBX Binary  ' or an ASCII FBX header"),
    (b"\x00garbage" * 100, "offset 0: expected 'Kaydara FBX Binary  '"),
    (b"v 1 2 3\nf 1 2 3\n", "offset 0: expected"),
])
def test_not_an_fbx(tmp_path: Path, content: bytes, expected: str) -> None:
    path = tmp_path / "bad.fbx"
    path.write_bytes(content)
    with pytest.raises(FbxError) as error:
        read_scene(path)
    message = str(error.value)
    assert message.startswith(f"{path}: not a readable FBX file") and expected in message
    assert "\n" not in message


def test_truncated_binary_names_the_offset(tmp_path: Path, fbx_dir: Path) -> None:
    path = tmp_path / "cut.fbx"
    path.write_bytes((fbx_dir / KENNEY).read_bytes()[:20000])
    with pytest.raises(FbxError, match=r"cut\.fbx: not a readable FBX file: offset \d+: node "
                                       r"'\w+' ends at \d+, .*\(truncated\)"):
        read_scene(path)


def test_truncated_ascii(tmp_path: Path, fbx_dir: Path) -> None:
    data = (fbx_dir / "ufbx/maya_pivots_7500_ascii.fbx").read_bytes()
    path = tmp_path / "cut.fbx"
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FbxError, match=r"'\{' blocks left open \(truncated\)"):
        read_scene(path)


def test_blend_shapes_are_read(fbx_dir: Path, worker: IsolatedWorker) -> None:
    """The README's 3 blend shapes of the barbarian: channels on 'hair' (2) and 'body' (1),
    each one shape at full weight 1, with animated weights in its clip; no warning."""
    raw = worker.call(extract, str(fbx_dir / "ufbx/blender_293_barbarian_7400_binary.fbx"),
                      label="barbarian")
    assert not [w for w in raw.warnings if "blend" in w]
    targets = {m.name: m.morph_targets for m in raw.meshes if m.morph_targets is not None}
    assert {name: t.channel_names for name, t in targets.items()} == {
        "hair": ["Left", "Right"], "body": ["Mouth"]}
    for t in targets.values():
        np.testing.assert_array_equal(t.shape_weights, 1.0)
        assert len(t.vertices) and np.abs(t.position_deltas).max() > 0
    weights = raw.clips[0].weights
    assert weights.shape == (len(raw.clips[0].translation), 3)
    assert (weights.max(axis=0) - weights.min(axis=0) > 0.3).all()  # every channel moves


def test_info_counts_match_the_readme(fbx_dir: Path) -> None:
    info = read_info(fbx_dir / KENNEY)
    assert info["version"] == 7700 and info["format"] == "binary"
    assert info["bones"] == 58 and info["skin_clusters"] == 45
    assert [(m["control_points"], m["corners"], m["triangles"]) for m in info["meshes"]] == [
        (804, 3256, 1604)]
    assert [(s["name"], s["keys"]) for s in info["stacks"]] == [("Take 001", 7038)]


ALL = sorted(str(p.relative_to(p.parents[1])) for p in
             (Path(__file__).resolve().parents[3] / "shared/assets/fbx").glob("*/*.fbx"))


@pytest.mark.parametrize("name", ALL)
def test_raw_scene_contract(fbx_dir: Path, worker: IsolatedWorker, name: str) -> None:
    """Every shared file reads; shapes, dtypes, hierarchy order and the corner mapping hold."""
    raw = worker.call(extract, str(fbx_dir / name), label=name)
    nodes = raw.nodes
    n = len(nodes)
    assert nodes.parents.dtype == np.int32 and (nodes.parents < np.arange(n)).all()
    assert nodes.levels[0, 0] == 0 and nodes.levels[-1, 1] == n
    assert np.allclose(np.linalg.norm(nodes.rotation, axis=1), 1, atol=1e-5)
    for mesh in raw.meshes:
        v = len(mesh.positions)
        assert mesh.indices.dtype == (np.uint16 if v <= 65535 else np.uint32)
        assert mesh.indices.max(initial=0) < max(v, 1)
        assert mesh.submeshes[:, 1].sum() == len(mesh.indices)
        assert (mesh.submeshes[:, 2] < len(mesh.materials)).all()
        assert mesh.corner_vertices.dtype == np.uint32
        if v:
            assert mesh.corner_vertices.max() == v - 1  # every vertex is used by a corner
    for skin in raw.skins:
        mesh = raw.meshes[skin.mesh]
        assert skin.weights.shape == skin.joints.shape and len(skin.weights) == len(
            mesh.positions)
        np.testing.assert_allclose(skin.weights.sum(axis=1), 1, atol=1e-5)
        assert (np.diff(skin.weights, axis=1) <= 0).all(), "influences sorted by weight"
        assert skin.joints.max() < len(skin.bones) and skin.bones.max() < n
        assert skin.inverse_bind.shape == (len(skin.bones), 4, 4)
    for clip in raw.clips:
        frames = round(clip.duration * clip.sample_rate) + 1
        assert clip.rotation.shape == (frames, n, 4) and clip.translation.shape == (frames, n, 3)
        if frames > 1:  # hemisphere-continuous
            assert (np.sum(clip.rotation[1:] * clip.rotation[:-1], axis=2) >= 0).all()
    matrix = np.asarray(raw.metadata["source_to_engine"])
    assert matrix.shape == (4, 4) and abs(np.linalg.det(matrix[:3, :3])) > 0


def test_kenney_is_in_metres(fbx_dir: Path, worker: IsolatedWorker) -> None:
    raw = worker.call(extract, str(fbx_dir / KENNEY), label="kenney")
    np.testing.assert_allclose(raw.metadata["source_to_engine"], np.diag([0.01] * 3 + [1]),
                               rtol=1e-6)
    assert raw.metadata["source_axes"] == ["+X", "+Y", "+Z"]
    world = world_matrices(raw.nodes.parents, raw.nodes.translation, raw.nodes.rotation,
                           raw.nodes.scale)
    corners = posed_corners(raw, 0, world)
    height = corners[:, 1].max() - corners[:, 1].min()
    # The reference .obj (Maya, cm) spans y = 0.3 .. 360.7 at frame 4: 3.6 m tall here.
    assert height == pytest.approx(3.6, abs=0.1)


def test_axes_and_units_of_the_file_are_converted(fbx_dir: Path, tmp_path: Path,
                                                  worker: IsolatedWorker) -> None:
    """The same ASCII scene declared Z up, front -Y, in inches: engine = 0.0254 * (x, z, -y)."""
    source = (fbx_dir / "ufbx/maya_pivots_7500_ascii.fbx").read_text()
    edits = {'"UpAxis", "int", "Integer", "",1': '"UpAxis", "int", "Integer", "",2',
             '"FrontAxis", "int", "Integer", "",2': '"FrontAxis", "int", "Integer", "",1',
             '"FrontAxisSign", "int", "Integer", "",1': '"FrontAxisSign", "int", "Integer", "",-1',
             '"UnitScaleFactor", "double", "Number", "",1': '"UnitScaleFactor", "double", '
                                                            '"Number", "",2.54'}
    for old, new in edits.items():
        assert old in source
        source = source.replace(old, new)
    changed = tmp_path / "z_up_inches.fbx"
    changed.write_text(source)
    original = worker.call(extract, str(fbx_dir / "ufbx/maya_pivots_7500_ascii.fbx"), label="a")
    converted = worker.call(extract, str(changed), label="b")
    assert converted.metadata["source_axes"] == ["+X", "+Z", "-Y"]

    def rest_corners(raw: RawScene) -> np.ndarray:
        nodes = raw.nodes
        return posed_corners(raw, 0, world_matrices(nodes.parents, nodes.translation,
                                                    nodes.rotation, nodes.scale))

    file_space = rest_corners(original) / 0.01
    expected = 0.0254 * np.c_[file_space[:, 0], file_space[:, 2], -file_space[:, 1]]
    np.testing.assert_allclose(rest_corners(converted), expected, atol=1e-6)
    mesh_a, mesh_b = original.meshes[0], converted.meshes[0]
    np.testing.assert_allclose(mesh_b.normals[:, 1], mesh_a.normals[:, 2], atol=1e-6)


def test_only_the_adapter_touches_ufbx() -> None:
    """ufbx.md: one adapter (the ``adapter`` package, whose modules alone use the pinning
    helpers); never ``scene.free()``; no ``find_vec3`` (rejects defaults)."""
    package = Path(__file__).resolve().parents[2] / "packages/fbx/src/sinewy/fbx"
    importers = sorted(str(p.relative_to(package)) for p in package.rglob("*.py")
                       if "import ufbx" in p.read_text())
    assert importers == ["adapter/binding.py", "adapter/clips.py"]
    outside = [p.name for p in package.glob("*.py") if "binding import" in p.read_text()]
    assert outside == []
    for source in (package / "adapter").glob("*.py"):
        text = source.read_text()
        calls = [line for line in text.splitlines() if ".free(" in line and "``" not in line]
        assert calls == [] and "find_vec3" not in text, source.name


@pytest.mark.parametrize("name", ALL)
def test_diagnosis_finds_nothing_in_valid_files(fbx_dir: Path, name: str) -> None:
    data = (fbx_dir / name).read_bytes()
    assert diagnose(data) == ""
    assert diagnose(data[: len(data) * 2 // 3]) != ""  # and something in a truncated one
