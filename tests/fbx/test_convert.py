"""convert_file / convert_batch: the written asset, determinism, cache, atomicity, the report."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from fbx_ascii import write_fbx
from fbx_playback import world_matrices
from sinewy.core.assets import ROTATION, load_asset
from sinewy.fbx.adapter import read_scene
from sinewy.fbx.convert import CONVERTER_VERSION, FRONTEND, convert_file
from sinewy.fbx.errors import FbxError
from sinewy.offline.batch import convert_batch, plan_jobs
from sinewy.offline.errors import ConvertError
from sinewy.offline.report import format_report
from sinewy.offline.skins import influence_error_mm, top_influences

KENNEY = "ufbx/maya_kenney_character_7700_binary.fbx"
SAUSAGE = "ufbx/blender_279_sausage_7400_binary.fbx"


@pytest.fixture(scope="module")
def kenney(fbx_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("kenney") / "kenney.snw"
    return out, convert_file(fbx_dir / KENNEY, out, detailed=True)


def test_asset_round_trips(fbx_dir: Path, kenney: tuple[Path, dict]) -> None:
    out, _ = kenney
    asset = load_asset(out)
    raw = read_scene(fbx_dir / KENNEY)
    assert asset.nodes.names == raw.nodes.names
    np.testing.assert_array_equal(asset.nodes.parents, raw.nodes.parents)
    mesh = asset.meshes[0]
    np.testing.assert_array_equal(mesh.positions, raw.meshes[0].positions)
    assert mesh.corner_vertices is None  # stored only with corner_map=True (--corner-map)
    assert mesh.indices.dtype == np.uint16 and len(mesh.indices) == 1604 * 3
    skin = asset.skins[0]
    assert skin.joints.dtype == np.uint16 and skin.joints.shape == (len(mesh.positions), 4)
    np.testing.assert_allclose(skin.weights.sum(axis=1), 1, atol=1e-6)
    meta = asset.metadata
    assert meta["source"] == "maya_kenney_character_7700_binary.fbx"
    assert meta["converter_version"] == CONVERTER_VERSION
    assert meta["options"] == {"max_error_mm": 0.1, "influences": 4, "quantise": True}
    assert len(meta["source_sha256"]) == 64
    np.testing.assert_allclose(meta["source_to_engine"], np.diag([0.01] * 3 + [1]), rtol=1e-6)
    assert [c.name for c in asset.clips] == ["Take 001"]


def test_lossless_clip_keeps_every_key(fbx_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "lossless.snw"
    convert_file(fbx_dir / SAUSAGE, out, max_error_mm=0)
    asset = load_asset(out)
    raw = read_scene(fbx_dir / SAUSAGE)
    for clip, raw_clip in zip(asset.clips, raw.clips, strict=True):
        assert clip.name == raw_clip.name and clip.sample_rate == raw_clip.sample_rate
        dense = {0: raw_clip.translation, 1: raw_clip.rotation, 2: raw_clip.scale}
        for k in range(clip.track_count):
            frames, values = clip.decode_track(k)
            expected = dense[int(clip.track_channel[k])][frames.astype(int),
                                                         int(clip.track_node[k])]
            if clip.track_channel[k] == ROTATION:  # q and -q are the same rotation
                values = values * np.sign(np.sum(values * expected, axis=1, keepdims=True))
            np.testing.assert_allclose(values, expected, atol=1e-6)


def test_same_input_same_bytes(fbx_dir: Path, tmp_path: Path, kenney: tuple[Path, dict]) -> None:
    again = tmp_path / "again.snw"
    convert_file(fbx_dir / KENNEY, again, detailed=True)
    assert again.read_bytes() == kenney[0].read_bytes()


def test_report_measures_each_step(kenney: tuple[Path, dict]) -> None:
    out, report = kenney
    dedup = report["dedup"]
    assert (dedup["corners"], dedup["vertices"]) == (3256, 1029)
    assert dedup["bytes_after"] <= 0.5 * dedup["bytes_before"]
    bind = report["inverse_bind"]
    assert bind["clusters"] == 45 and bind["bytes_after"] <= 0.5 * bind["bytes_before"]
    clip = report["clips"][0]
    assert clip["max_error_mm"] <= 0.1
    assert clip["lossless"]["max_error_mm"] < 0.01  # float32 rounding only
    assert clip["bytes_stored"] < clip["unquantised"]["bytes_stored"] < clip["bytes_raw"]
    assert report["size"]["snw"] == out.stat().st_size < report["size"]["source"]
    text = format_report(report)
    for step in ("vertex de-duplication", "top-4 weights", "merged inverse bind",
                 "constant and rest-pose tracks", "key reduction", "quantisation", "final size"):
        assert step in text


def test_top_influences_cost_is_measured(fbx_dir: Path) -> None:
    raw = read_scene(fbx_dir / SAUSAGE)
    skin = raw.skins[0]
    assert skin.weights.shape[1] >= 2
    kept = top_influences(skin, 1)
    assert (kept.weights[:, 0] == 1).all() and (kept.weights[:, 1:] == 0).all()
    np.testing.assert_array_equal(kept.joints[:, 0], skin.joints[:, 0])
    cost = influence_error_mm(raw, skin, kept)
    assert cost["vertices_cut"] == int((skin.weights[:, 1] > 0).sum()) > 0
    assert cost["clips_mm"] > 1.0  # one bone per vertex visibly tears a bending sausage
    # Check one frame by hand: full blend vs top-1, largest displacement in mm.
    clip = raw.clips[1]
    world = world_matrices(raw.nodes.parents, clip.translation[5], clip.rotation[5],
                           clip.scale[5])
    palette = world[skin.bones] @ skin.inverse_bind
    p = np.c_[raw.meshes[0].positions, np.ones(len(skin.weights))]
    full = np.einsum("vm,vmij,vj->vi", skin.weights, palette[skin.joints], p)
    top = np.einsum("vij,vj->vi", palette[skin.joints[:, 0]], p)
    assert cost["clips_mm"] >= np.linalg.norm(full - top, axis=1).max() * 1000 - 1e-6


ANIMATION_WITH_SKELETON = "assimp/animation_with_skeleton.fbx"  # up to 6 influences


def test_top_influences_store_width_4_or_8(fbx_dir: Path) -> None:
    raw = read_scene(fbx_dir / ANIMATION_WITH_SKELETON)
    skin = raw.skins[0]
    assert np.count_nonzero(skin.weights, axis=1).max() == 6
    for count in range(1, 9):
        kept = top_influences(skin, count)
        keep = min(count, 6)
        assert kept.joints.shape == kept.weights.shape == (len(skin.weights),
                                                           4 if count <= 4 else 8)
        assert kept.joints.dtype == np.uint16 and kept.weights.dtype == np.float32
        np.testing.assert_allclose(kept.weights.sum(axis=1), 1, atol=1e-6)
        assert (kept.weights[:, keep:] == 0).all() and (kept.joints[:, keep:] == 0).all()
        expected = skin.weights[:, :keep] / skin.weights[:, :keep].sum(axis=1, keepdims=True)
        np.testing.assert_allclose(kept.weights[:, :keep], expected, rtol=1e-6)
        used = kept.weights[:, :keep] > 0
        np.testing.assert_array_equal(kept.joints[:, :keep][used], skin.joints[:, :keep][used])
    # A skin that needs 4 or fewer is stored 4 wide even when up to 8 are asked for.
    sausage = read_scene(fbx_dir / SAUSAGE).skins[0]
    assert top_influences(sausage, 8).joints.shape == (len(sausage.weights), 4)


def test_influences_option_round_trips_and_keys_the_cache(fbx_dir: Path, tmp_path: Path) -> None:
    out = tmp_path / "a.snw"
    [first] = convert_batch([fbx_dir / ANIMATION_WITH_SKELETON], out)
    assert not first["cached"]
    [eight] = convert_batch([fbx_dir / ANIMATION_WITH_SKELETON], out, influences=8)
    assert not eight["cached"]  # the option is part of the cache key
    asset = load_asset(out)
    assert asset.metadata["options"]["influences"] == 8 and asset.skins[0].joints.shape[1] == 8
    [again] = convert_batch([fbx_dir / ANIMATION_WITH_SKELETON], out, influences=8)
    assert again["cached"]
    [four] = convert_batch([fbx_dir / ANIMATION_WITH_SKELETON], out, influences=4)
    assert not four["cached"] and load_asset(out).skins[0].joints.shape[1] == 4


def test_report_says_what_the_cut_costs(fbx_dir: Path, tmp_path: Path) -> None:
    report = convert_file(fbx_dir / ANIMATION_WITH_SKELETON, tmp_path / "a.snw", detailed=True)
    [mesh] = report["influences"]["meshes"]
    assert (mesh["mesh"], mesh["vertices_cut"], mesh["vertices"]) == ("Cube", 2879, 4220)
    assert mesh["clips_mm"] > 600  # measured 622.6 mm on a 71 m model
    text = format_report(report)
    assert "top-4 weights: up to 6 influences per vertex, stored 4 per vertex" in text
    assert "mesh 'Cube': 2879 of 4220 vertices lost influences, error 622." in text
    assert "--influences 6 keeps every influence" in text
    report = convert_file(fbx_dir / ANIMATION_WITH_SKELETON, tmp_path / "b.snw", influences=6,
                          detailed=True)
    text = format_report(report)
    assert "top-6 weights: up to 6 influences per vertex, stored 8 per vertex" in text
    assert "lost influences" not in text and "--influences" not in text


@pytest.mark.parametrize("influences", [0, 9, -1, 2.5, True])
def test_bad_influences(influences: object) -> None:
    with pytest.raises(ConvertError, match=rf"^--influences {influences}: expected a whole number "
                                       r"1\.\.8 \(skin influences kept per vertex\)$"):
        convert_file("x.fbx", "x.snw", influences=influences)


def test_bad_options() -> None:
    with pytest.raises(ConvertError, match="max-error -1"):
        convert_file("x.fbx", "x.snw", max_error_mm=-1)


def test_failure_leaves_no_file(tmp_path: Path) -> None:
    src = tmp_path / "broken.fbx"
    src.write_bytes(b"Kaydara FBX Binary  \x00\x1a\x00" + b"\xff" * 40)
    dst = tmp_path / "out" / "broken.snw"
    with pytest.raises(FbxError, match=r"broken\.fbx: not a readable FBX file"):
        convert_file(src, dst)
    assert not dst.exists()
    dst.parent.mkdir(exist_ok=True)
    dst.write_bytes(b"previous")
    with pytest.raises(FbxError):
        convert_file(src, dst)
    assert dst.read_bytes() == b"previous"
    assert sorted(p.name for p in dst.parent.iterdir()) == ["broken.snw"]


@pytest.fixture()
def library(fbx_dir: Path, tmp_path: Path) -> Path:
    """A small folder tree of FBX files (copies in the test's temporary folder)."""
    root = tmp_path / "library"
    (root / "props").mkdir(parents=True)
    shutil.copy(fbx_dir / "ufbx/maya_cube_7100_binary.fbx", root / "cube.fbx")
    shutil.copy(fbx_dir / "assimp/box.fbx", root / "props" / "box.FBX")
    (root / "props" / "notes.txt").write_text("not an fbx")
    return root


def test_batch_mirrors_folders_and_caches(library: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    first = convert_batch([library], out)
    assert sorted(str(Path(r["output"]).relative_to(out)) for r in first) == [
        "cube.snw", "props/box.snw"]
    assert all(not r["cached"] and "error" not in r for r in first)
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("*.snw")}
    second = convert_batch([library], out)
    assert all(r["cached"] for r in second)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.snw")} == stamps
    # A changed input or changed options convert again; the others stay cached.
    (library / "cube.fbx").write_bytes((library / "cube.fbx").read_bytes() + b"\0" * 16)
    third = convert_batch([library], out)
    assert [r["cached"] for r in third] == [False, True]
    fourth = convert_batch([library], out, max_error_mm=0.5)
    assert not any(r["cached"] for r in fourth)


def test_batch_process_pool_matches_serial(library: Path, tmp_path: Path) -> None:
    convert_batch([library], tmp_path / "serial")
    results = convert_batch([library], tmp_path / "pool", jobs=2)
    assert all("error" not in r for r in results)
    for path in (tmp_path / "serial").rglob("*.snw"):
        twin = tmp_path / "pool" / path.relative_to(tmp_path / "serial")
        assert twin.read_bytes() == path.read_bytes()


def test_batch_reports_each_failure(library: Path, tmp_path: Path) -> None:
    (library / "props" / "bad.fbx").write_bytes(b"garbage")
    results = convert_batch([library], tmp_path / "out")
    errors = [r["error"] for r in results if "error" in r]
    assert len(errors) == 1 and errors[0].startswith(str(library / "props" / "bad.fbx"))
    assert sum("error" not in r for r in results) == 2


def test_plan_jobs(tmp_path: Path) -> None:
    (tmp_path / "a.fbx").touch()
    assert plan_jobs([tmp_path / "a.fbx"], tmp_path / "x.snw")[0].dst == str(tmp_path / "x.snw")
    assert plan_jobs([tmp_path / "a.fbx"], tmp_path / "o")[0].dst == str(tmp_path / "o/a.snw")
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "a.fbx").touch()
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConvertError, match=r"empty: no \.fbx files in this folder"):
        plan_jobs([tmp_path / "empty"], tmp_path / "o", [FRONTEND])
    with pytest.raises(ConvertError, match="would also be written"):
        plan_jobs([tmp_path / "a.fbx", tmp_path / "b" / "a.fbx"], tmp_path / "o")


def test_unwritable_output_is_one_error(fbx_dir: Path, tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("a file where a folder should be")
    with pytest.raises(FbxError, match=r"box\.fbx: cannot write .*file/box\.snw"):
        convert_file(fbx_dir / "assimp/box.fbx", blocker / "box.snw")


def test_converter_version_covers_every_module_that_shapes_the_output() -> None:
    """The cache key's code digest reads the source of every sinewy module the converter runs
    (core.math too: the reducer's choices go through it), so changing any of them converts
    again. Only modules that cannot change an output's bytes are left out."""
    import subprocess
    import sys

    from sinewy.fbx.convert import DIGESTED_FILES, DIGESTED_FOLDERS

    code = ("import sys, sinewy.fbx.convert, sinewy.fbx.cli; print('\\n'.join(m.__file__ for "
            "n, m in sys.modules.items() if n.startswith('sinewy.') and "
            "getattr(m, '__file__', None)))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    unaffecting = {"core/__init__.py", "core/console.py", "core/errors.py", "core/exports.py",
                   "core/fileio.py", "fbx/__init__.py"}
    missed = [f for f in loaded if not any(Path(f).parent == d for d in DIGESTED_FOLDERS)
              and Path(f) not in DIGESTED_FILES
              and "/".join(Path(f).parts[-2:]) not in unaffecting]
    assert missed == []


def test_an_unreadable_input_fails_its_own_file(library: Path, tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """An input that cannot be read (permissions, a vanished file) is that file's error line;
    the rest of the batch converts."""
    import sinewy.fbx.convert as convert

    real = convert.file_sha256

    def sha256(path: str | Path) -> str:
        if Path(path).name == "cube.fbx":
            raise PermissionError(13, "Permission denied", str(path))
        return real(path)

    monkeypatch.setattr(convert, "file_sha256", sha256)
    results = convert_batch([library], tmp_path / "out")
    assert [r.get("error") for r in results] == [
        f"{library / 'cube.fbx'}: cannot read: Permission denied", None]


def test_a_folder_is_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(FbxError, match=rf"^{tmp_path}: is a folder, expected an FBX file$"):
        convert_file(tmp_path, tmp_path / "x.snw")
    from sinewy.fbx.adapter import read_info

    with pytest.raises(FbxError, match=rf"^{tmp_path}: is a folder, expected an FBX file$"):
        read_info(tmp_path)
    fifo = tmp_path / "pipe.fbx"
    os.mkfifo(fifo)
    with pytest.raises(FbxError, match=rf"^{fifo}: is not a regular file, expected an FBX file$"):
        convert_file(fifo, tmp_path / "x.snw")


def test_an_unexpected_failure_fails_its_own_file(library: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A converter bug on one file (any exception) is that file's error line, not the end of a
    long batch with a traceback."""
    import sinewy.fbx.convert as convert

    real = convert.read_scene

    def read(path: str | Path, **options: object) -> object:
        if Path(path).name == "cube.fbx":
            raise ZeroDivisionError("float division by zero")
        return real(path, **options)

    monkeypatch.setattr(convert, "read_scene", read)
    results = convert_batch([library], tmp_path / "out")
    assert [r.get("error") for r in results] == [
        f"{library / 'cube.fbx'}: internal error (ZeroDivisionError: float division by zero); "
        "please report it with the file", None]


def test_influence_cost_of_long_clips_in_bounded_memory(fbx_dir: Path) -> None:
    """``--report``'s influence cut measurement works through the frames in parts: a long clip
    on a dense skin (here 2879 cut vertices x 6 influences x 120 frames, 265 MB of palette
    matrices at once) stays within a few tens of MB, with the same result."""
    import dataclasses
    import tracemalloc

    raw = read_scene(fbx_dir / ANIMATION_WITH_SKELETON)
    skin, clip = raw.skins[0], raw.clips[0]
    kept = top_influences(skin, 4)
    expected = influence_error_mm(raw, skin, kept)
    repeat = -(-120 // len(clip.translation))
    long_clip = dataclasses.replace(
        clip, translation=np.tile(clip.translation, (repeat, 1, 1))[:120],
        rotation=np.tile(clip.rotation, (repeat, 1, 1))[:120],
        scale=np.tile(clip.scale, (repeat, 1, 1))[:120])
    long_raw = dataclasses.replace(raw, clips=[long_clip])
    tracemalloc.start()
    try:
        measured = influence_error_mm(long_raw, skin, kept)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert measured == pytest.approx(expected, rel=1e-9)
    assert peak < 64 * 2**20, f"peak {peak / 2**20:.0f} MiB"  # 19 MiB measured


def test_a_scene_without_nodes_converts_to_an_empty_asset(tmp_path: Path) -> None:
    """An FBX holding no objects (an empty export) is a valid, empty .snw, not an error."""
    src = tmp_path / "empty.fbx"
    src.write_text("; FBX 7.4.0 project file\nFBXHeaderExtension:  {\n\tFBXHeaderVersion: 1003\n"
                   "\tFBXVersion: 7400\n}\nObjects:  {\n}\nConnections:  {\n}\n")
    convert_file(src, tmp_path / "empty.snw")
    asset = load_asset(tmp_path / "empty.snw")
    assert len(asset.nodes) == 0 and asset.nodes.levels.shape == (0, 2)
    assert asset.meshes == [] and asset.skins == []


def test_a_pool_process_that_dies_fails_its_files(library: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """With ``-j``, a worker process killed under a job (SIGKILL, as the OOM killer sends) is
    that file's error line; the pool starts a fresh process and the other files convert."""
    import misbehaving
    import sinewy.offline.batch as batch

    monkeypatch.setattr(batch, "run_remote_job", misbehaving.dies_on_cube)
    results = convert_batch([library], tmp_path / "out", jobs=2)
    assert [r.get("error") for r in results] == [
        f"{library / 'cube.fbx'}: worker process crashed (signal 9, SIGKILL)", None]
    assert sorted(p.name for p in (tmp_path / "out").rglob("*")) == ["box.snw", "props"]


def test_an_output_that_is_a_folder_is_refused_before_converting(
        fbx_dir: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import sinewy.fbx.convert as convert

    def never(*args: object, **options: object) -> None:
        raise AssertionError("read before the output was checked")

    monkeypatch.setattr(convert, "read_scene", never)
    folder = tmp_path / "hero.snw"
    folder.mkdir()
    src = fbx_dir / "assimp/box.fbx"
    with pytest.raises(FbxError) as error:
        convert_file(src, folder)
    assert str(error.value) == f"{src}: cannot write {folder}: it is a folder, expected a file"
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(FbxError, match=r"cannot write .*file/box\.snw: .*file is a file"):
        convert_file(src, blocker / "box.snw")


@pytest.mark.parametrize("model", [False, True])
def test_a_stack_without_keys_or_nodes_converts_to_an_empty_clip(tmp_path: Path,
                                                                   model: bool) -> None:
    """A stack that animates nothing (no keys; or a scene without nodes at all) is kept as a
    clip with its name and length and no tracks, like any clip whose tracks are all rest."""
    src = write_fbx(tmp_path / "still.fbx", model=model, stack_seconds=1.0)
    report = convert_file(src, tmp_path / "still.snw", detailed=True)
    asset = load_asset(tmp_path / "still.snw")
    assert len(asset.nodes.names) == int(model)
    [clip] = asset.clips
    assert (clip.name, clip.duration, clip.track_count) == ("Take 001", 1.0, 0)
    assert "clip 'Take 001': 25 frames" in format_report(report)


def test_an_edited_output_with_the_right_cache_key_is_converted_again(library: Path,
                                                                      tmp_path: Path) -> None:
    """The cache key is bound to the content: an output rewritten by the format's own writer
    (every crc32 right, every metadata field kept, the cache key included) with moved vertices
    is not up to date, and converting again restores the real output."""
    import dataclasses

    from sinewy.core.assets import write_asset

    out = tmp_path / "out"
    convert_batch([library], out)
    cube = out / "cube.snw"
    real = cube.read_bytes()
    asset = load_asset(cube)
    write_asset(cube, dataclasses.replace(asset, metadata=dict(asset.metadata), meshes=[
        dataclasses.replace(m, positions=m.positions * 2) for m in asset.meshes]))
    assert load_asset(cube).metadata["cache_key"] == asset.metadata["cache_key"]
    assert cube.read_bytes() != real
    results = convert_batch([library], out)
    assert [r["cached"] for r in results] == [False, True]
    assert cube.read_bytes() == real
