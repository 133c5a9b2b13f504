"""``sinewy view`` watches its file: a changed ``.snw`` is shown again on the clip of the same
name, at its time, with the new clip list; a changed FBX is converted again into the cache
first; a broken file keeps what is shown, with one error line."""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import pytest
from sinewy.anim.viewer import Viewer, add_view_command, build_viewer
from sinewy.core.assets import load_asset, write_asset
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.watch import Watcher
from sinewy.fbx.convert import convert_file

pytestmark = pytest.mark.gl


def viewer_app(*args: str):
    parser = argparse.ArgumentParser()
    add_view_command(parser.add_subparsers())
    app = build_viewer(parser.parse_args(["view", *args, "--headless", "--size", "48x36"]))
    app.resource(Watcher).interval = 0.0  # look every frame
    return app


def moved_over(path: Path, part: Path, step: int) -> None:
    os.utime(part, ns=(step * 10**9, step * 10**9))
    os.replace(part, path)


def hero(seed: int, clips: int, keys: int, names: tuple[str, ...]):
    asset = synthetic_asset(vertices=200, bones=8, keys=keys, clips=clips, seed=seed)
    for clip, name in zip(asset.clips, names, strict=True):
        clip.name = name
    return asset


def test_a_changed_snw_is_shown_again_on_its_clip(tmp_path: Path, capsys) -> None:
    path = tmp_path / "hero.snw"
    write_asset(path, hero(6, 2, 300, ("Walk", "Wave")))
    app = viewer_app(str(path), "--clip", "Walk", "--crowd", "2")
    for _ in range(5):
        app.update()
    viewer = app.resource(Viewer)
    times = [instance.animator.time for instance in viewer.instances]
    new = hero(7, 1, 900, ("Walk",))
    write_asset(tmp_path / "part.snw", new)
    moved_over(path, tmp_path / "part.snw", 2)
    app.update()
    assert [label for label, _ in viewer.entries] == [
        f"Walk ({new.clips[0].duration:.2f} s)", "rest pose"]
    assert viewer.current == 0
    for instance, time in zip(viewer.instances, times, strict=True):
        assert instance.animator.clip.name == "Walk"
        assert instance.animator.duration == pytest.approx(new.clips[0].duration)
        assert instance.animator.time == pytest.approx(time + 1 / 30)  # on from its own time
    assert viewer.instances[0].loaded.asset.meshes[0].vertex_count == new.meshes[0].vertex_count

    (tmp_path / "part.snw").write_bytes(b"half a file")
    moved_over(path, tmp_path / "part.snw", 3)
    for _ in range(3):
        app.update()
    assert viewer.instances[0].animator.clip.name == "Walk"
    err = capsys.readouterr().err
    assert err.count("hero.snw: not reloaded, kept the previous one") == 1, err
    app.shutdown()


def test_a_changed_fbx_is_converted_again(fbx_dir: Path, tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    source = tmp_path / "hero.fbx"
    shutil.copy(fbx_dir / "ufbx" / "blender_279_sausage_7400_binary.fbx", source)
    app = viewer_app(str(source))
    app.update()
    viewer = app.resource(Viewer)
    assert "Skeleton|Spin" in [clip.name for _, clip in viewer.entries if clip]

    other = fbx_dir / "ufbx" / "maya_game_sausage_7500_binary_combined.fbx"
    shutil.copy(other, tmp_path / "part.fbx")
    moved_over(source, tmp_path / "part.fbx", 2)
    app.update()
    convert_file(other, tmp_path / "expected.snw")  # what the viewer must show now
    expected = load_asset(tmp_path / "expected.snw")
    shown = viewer.instances[0].loaded.asset
    assert [clip.name for clip in shown.clips] == [clip.name for clip in expected.clips]
    assert [m.vertex_count for m in shown.meshes] == [m.vertex_count for m in expected.meshes]
    assert [clip.name for _, clip in viewer.entries if clip] == [c.name for c in expected.clips]
    out = capsys.readouterr().out
    assert out.count("sinewy view: converted") == 2 and "reloaded; clips: 1 " in out
    app.shutdown()
