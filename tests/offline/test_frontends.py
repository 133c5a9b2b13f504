"""The front-ends of the offline pipeline: found through ``sinewy.frontends``, chosen by
extension, their errors one kind, their versions covering the shared code, and one batch
converting both formats alike in this process and in worker processes."""

from __future__ import annotations

import importlib.metadata
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from gltf_build import Builder, triangle_scene
from sinewy.core.assets import load_asset
from sinewy.core.errors import SinewyError
from sinewy.fbx.errors import FbxError
from sinewy.gltf.errors import GltfError
from sinewy.offline import frontends
from sinewy.offline.batch import Job, convert_batch
from sinewy.offline.errors import ConvertError

FBX = Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "fbx" / "ufbx" / \
    "maya_cube_7100_binary.fbx"


def _quad(path: Path) -> Path:
    b = Builder()
    triangle_scene(b, indices=[0, 1, 2, 0, 2, 3])
    return b.glb(path) if path.suffix == ".glb" else b.gltf(path)


def test_both_front_ends_are_found_through_their_entry_points() -> None:
    import sinewy.fbx.convert as fbx
    import sinewy.gltf.convert as gltf

    found = {e.name: e for e in importlib.metadata.entry_points(group=frontends.ENTRY_POINTS)}
    assert found["fbx"].load() is fbx.FRONTEND and found["gltf"].load() is gltf.FRONTEND
    for name, entry in found.items():
        assert entry.dist.name == frontends.installed()[name].distribution
    assert frontends.suffixes() == (".fbx", ".glb", ".gltf")
    assert fbx.FRONTEND.version == fbx.CONVERTER_VERSION != gltf.CONVERTER_VERSION


def test_the_front_end_by_extension(monkeypatch: pytest.MonkeyPatch) -> None:
    assert frontends.frontend_for("a/Hero.FBX").name == "fbx"
    assert frontends.frontend_for("robot.glb").name == "gltf"
    assert frontends.frontend_for("scene.gltf").name == "gltf"
    with pytest.raises(ConvertError, match=r"^x\.obj: extension '\.obj', expected one of "
                                           r"\.fbx, \.glb, \.gltf$"):
        frontends.frontend_for("x.obj")
    fbx = frontends.installed()["fbx"]
    assert frontends.frontend_for("take.bin", [fbx]) is fbx  # its own command: any name
    # a job names its front-end; a worker without it says so (no internal error)
    assert Job("take.bin", "t.snw", "fbx").reader() is fbx
    with pytest.raises(ConvertError, match=r"^x\.glb: the usd front-end is not installed here$"):
        Job("x.glb", "x.snw", "usd").reader()
    monkeypatch.setattr(frontends, "installed", lambda: {"fbx": fbx})
    with pytest.raises(ConvertError, match=r"^q\.glb: converting a \.glb file needs "
                                           r"sinewy-gltf, which is not installed"):
        frontends.frontend_for("q.glb")


def test_every_front_end_error_is_a_convert_error() -> None:
    for kind in (FbxError, GltfError):
        assert issubclass(kind, ConvertError) and issubclass(kind, SinewyError)
    assert not issubclass(GltfError, FbxError) and not issubclass(FbxError, GltfError)


def test_the_gltf_version_covers_every_module_that_shapes_the_output() -> None:
    """As the FBX front-end's (tests/fbx/test_convert.py): every module its conversion loads is
    in a digested folder or file, or cannot change the bytes."""
    from sinewy.gltf.convert import DIGESTED_FOLDERS
    from sinewy.offline.convert import DIGESTED_FILES

    code = ("import sys, sinewy.gltf.convert, sinewy.gltf.cli, sinewy.offline.batch; "
            "print('\\n'.join(m.__file__ for n, m in sys.modules.items() "
            "if n.startswith('sinewy.') and getattr(m, '__file__', None)))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    unaffecting = {"core/__init__.py", "core/console.py", "core/errors.py", "core/exports.py",
                   "core/fileio.py", "gltf/__init__.py"}
    missed = [f for f in loaded if not any(Path(f).parent == d for d in DIGESTED_FOLDERS)
              and Path(f) not in DIGESTED_FILES
              and "/".join(Path(f).parts[-2:]) not in unaffecting]
    assert missed == []
    assert not any("/fbx/" in f for f in loaded)  # the glTF front-end never loads the FBX one


@pytest.mark.parametrize("jobs", [1, 2])
def test_one_batch_converts_both_formats_alike(tmp_path: Path, jobs: int) -> None:
    """A folder of .glb, .gltf (with its .bin: converted in the client) and .fbx files (when the
    shared one is there), in this process or in 2 worker processes: the same bytes either way,
    every output loads, and a second run keeps them all."""
    source = tmp_path / "in"
    (source / "sub").mkdir(parents=True)
    _quad(source / "a.glb")
    _quad(source / "sub" / "b.gltf")
    names = ["a.snw", "sub/b.snw"]
    if FBX.is_file():
        shutil.copy(FBX, source / "cube.fbx")
        names.append("cube.snw")
    out = tmp_path / f"out{jobs}"
    results = convert_batch([source], out, jobs=jobs, max_error_mm=0.1)
    assert [r.get("error") for r in results] == [None] * len(names)
    assert sorted(Path(r["output"]).relative_to(out).as_posix() for r in results) == \
        sorted(names)
    assert load_asset(out / "a.snw").meshes[0].triangle_count == 2
    assert load_asset(out / "sub" / "b.snw").metadata["source"] == "b.gltf"
    if FBX.is_file():
        assert load_asset(out / "cube.snw").metadata["converter_version"].startswith("sinewy-fbx")
    if jobs > 1:
        sequential = tmp_path / "out1"
        convert_batch([source], sequential, max_error_mm=0.1)
        for name in names:
            assert (out / name).read_bytes() == (sequential / name).read_bytes(), name
    again = convert_batch([source], out, jobs=jobs, max_error_mm=0.1)
    assert all(r.get("cached") for r in again), again
