"""``sinewy-anim pose``: clip selection, OBJ output (groups, vertices, faces), source space,
clear errors for bad files and clip names."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from reference_frames import read_obj
from sinewy.anim.cli import AnimError, find_clip, main, pose_asset
from sinewy.core.assets import write_asset
from sinewy.core.assets.synthetic import synthetic_asset


@pytest.fixture(scope="module")
def snw(tmp_path_factory: pytest.TempPathFactory) -> Path:
    asset = synthetic_asset(vertices=100, bones=6, keys=200, clips=3, seed=5)
    asset.clips[1].name = "Armature|Walk"
    asset.clips[2].name = "Armature|Run"
    asset.metadata["source_to_engine"] = np.diag([0.01, 0.01, 0.01, 1.0]).astype(np.float32)
    path = tmp_path_factory.mktemp("cli") / "char.snw"
    write_asset(path, asset)
    return path


def read_vertices(path: Path) -> np.ndarray:
    return np.array([[float(x) for x in line.split()[1:4]]
                     for line in path.read_text().splitlines() if line.startswith("v ")])


def test_pose_writes_skinned_obj(snw: Path, tmp_path: Path) -> None:
    from sinewy.core.assets import load_asset

    asset = load_asset(snw)
    out = tmp_path / "walk.obj"
    assert main(["pose", str(snw), "--clip", "walk", "--time", "0.2", "-o", str(out)]) == 0
    expected = pose_asset(asset, asset.clips[1], 0.2)[0]
    np.testing.assert_allclose(read_vertices(out), expected, atol=1e-5)
    mesh = asset.meshes[0]
    obj = read_obj(out)
    assert list(obj.groups) == [asset.nodes.names[mesh.node]]
    assert len(obj.groups[asset.nodes.names[mesh.node]]) == len(mesh.indices)


def test_source_space_and_rest(snw: Path, tmp_path: Path) -> None:
    from sinewy.core.assets import load_asset

    asset = load_asset(snw)
    engine, source = tmp_path / "e.obj", tmp_path / "s.obj"
    assert main(["pose", str(snw), "--rest", "-o", str(engine)]) == 0
    assert main(["pose", str(snw), "--rest", "--source-space", "-o", str(source)]) == 0
    np.testing.assert_allclose(read_vertices(source), read_vertices(engine) * 100, rtol=1e-5,
                               atol=1e-4)
    np.testing.assert_allclose(read_vertices(engine), pose_asset(asset, None, 0.0)[0], atol=1e-5)


def test_clip_selection(snw: Path) -> None:
    from sinewy.core.assets import load_asset

    asset = load_asset(snw)
    assert find_clip(asset, None) is asset.clips[0]
    assert find_clip(asset, "2") is asset.clips[2]
    assert find_clip(asset, "Armature|Run") is asset.clips[2]
    assert find_clip(asset, "RUN") is asset.clips[2]
    with pytest.raises(AnimError, match="several clips"):
        find_clip(asset, "Armature")
    with pytest.raises(AnimError, match="no clip matches 'jump'"):
        find_clip(asset, "jump")
    with pytest.raises(AnimError, match="out of range"):
        find_clip(asset, "9")


def test_errors_are_one_line(snw: Path, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "x.obj"
    assert main(["pose", str(snw), "--clip", "jump", "-o", str(out)]) == 2
    assert "no clip matches 'jump'" in capsys.readouterr().err
    bad = tmp_path / "bad.snw"
    bad.write_bytes(b"not an asset at all" * 10)
    assert main(["pose", str(bad), "-o", str(out)]) == 2
    assert str(bad) in capsys.readouterr().err
    assert main(["pose", str(tmp_path / "missing.snw"), "-o", str(out)]) == 2
    assert "missing.snw" in capsys.readouterr().err
    assert not out.exists()


def test_console_script(snw: Path, tmp_path: Path) -> None:
    out = tmp_path / "c.obj"
    done = subprocess.run([sys.executable, "-m", "sinewy.anim.cli", "pose", str(snw), "--time",
                           "0.1", "-o", str(out)], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert out.read_text().count("\nv ") > 0


@pytest.mark.parametrize(("arguments", "expected"), [
    (["--time", "-0.5"], "--time -0.5: expected seconds within clip 'clip_0' (0..0.233333)"),
    (["--time", "1000"], "--time 1000: expected seconds within clip 'clip_0' (0..0.233333)"),
    (["--time", "nan"], "--time nan: expected seconds within clip 'clip_0' (0..0.233333)"),
    (["--rest", "--time", "0.2"], "--rest poses the un-animated scene: it takes no --time"),
    (["--rest", "--clip", "walk"], "--rest poses the un-animated scene: it takes no --clip"),
    (["--clip", ""], "clip '': expected a clip name, a part of one, or an index"),
])
def test_bad_options_are_one_line(snw: Path, tmp_path: Path, capsys: pytest.CaptureFixture,
                                  arguments: list[str], expected: str) -> None:
    out = tmp_path / "x.obj"
    assert main(["pose", str(snw), *arguments, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err, err
    assert not out.exists()


def test_time_at_the_ends_of_the_clip(snw: Path, tmp_path: Path) -> None:
    from sinewy.core.assets import load_asset

    clip = load_asset(snw).clips[0]
    half_sample = 0.5 / clip.sample_rate
    for time in (0.0, clip.duration, round(clip.duration, 2), clip.duration + half_sample * 0.99):
        assert main(["pose", str(snw), "--time", repr(time), "-o", str(tmp_path / "t.obj")]) == 0
    assert main(["pose", str(snw), "--time", repr(clip.duration + half_sample * 1.01),
                 "-o", str(tmp_path / "t.obj")]) == 2


@pytest.mark.parametrize("where", ["missing/out.obj", "file.txt/out.obj", "."])
def test_unwritable_output_names_the_output(snw: Path, tmp_path: Path,
                                            capsys: pytest.CaptureFixture, where: str) -> None:
    (tmp_path / "file.txt").write_text("x")
    out = tmp_path / where
    assert main(["pose", str(snw), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"cannot write {out}" in err and ".tmp" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_source_space_restores_a_mirrored_source_winding(tmp_path: Path) -> None:
    """The converter reverses the triangles of a mirroring (left-handed) source so they face
    out in the engine; written back in the source's axes they must be reversed again."""
    asset = synthetic_asset(vertices=60, bones=3, keys=20, clips=1, seed=2)
    asset.metadata["source_to_engine"] = np.diag([-0.01, 0.01, 0.01, 1.0]).astype(np.float32)
    path = tmp_path / "mirrored.snw"
    write_asset(path, asset)
    engine, source = tmp_path / "e.obj", tmp_path / "s.obj"
    assert main(["pose", str(path), "--rest", "-o", str(engine)]) == 0
    assert main(["pose", str(path), "--rest", "--source-space", "-o", str(source)]) == 0

    def faces(obj: Path) -> list[list[str]]:
        return [line.split()[1:] for line in obj.read_text().splitlines()
                if line.startswith("f ")]

    assert faces(source) == [face[::-1] for face in faces(engine)]
    # Unmirrored axes keep the winding.
    asset.metadata["source_to_engine"] = np.diag([0.01, 0.01, 0.01, 1.0]).astype(np.float32)
    write_asset(path, asset)
    assert main(["pose", str(path), "--rest", "--source-space", "-o", str(source)]) == 0
    assert faces(source) == faces(engine)


def test_a_name_shared_by_two_clips_asks_for_the_index(snw: Path) -> None:
    from sinewy.core.assets import load_asset

    asset = load_asset(snw)
    asset.clips[2].name = asset.clips[1].name
    with pytest.raises(AnimError, match=r"'Armature\|Walk' names clips 1 and 2: give the index"):
        find_clip(asset, "Armature|Walk")
    assert find_clip(asset, "2") is asset.clips[2]


def test_gpu_pose_matches_the_cpu_pose(snw: Path, tmp_path: Path) -> None:
    cpu, gpu = tmp_path / "cpu.obj", tmp_path / "gpu.obj"
    for out, extra in ((cpu, []), (gpu, ["--gpu"])):
        assert main(["pose", str(snw), "--clip", "run", "--time", "0.15", *extra,
                     "-o", str(out)]) == 0
    a, b = read_vertices(cpu), read_vertices(gpu)
    size = np.linalg.norm(a.max(axis=0) - a.min(axis=0))
    assert a.shape == b.shape and np.abs(a - b).max() <= 1e-4 * size
    assert cpu.read_text().splitlines()[1:][-5:] == gpu.read_text().splitlines()[1:][-5:]


def test_gpu_without_a_gl_context_is_one_line(snw: Path, tmp_path: Path, monkeypatch,
                                              capsys: pytest.CaptureFixture) -> None:
    import moderngl

    def no_context(**kwargs):
        raise RuntimeError("eglInitialize failed\n(0x3001)")

    monkeypatch.setattr(moderngl, "create_standalone_context", no_context)
    out = tmp_path / "x.obj"
    assert main(["pose", str(snw), "--gpu", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs a headless EGL OpenGL 4.3 context" in err, err
    assert not out.exists()
