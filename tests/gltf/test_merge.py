"""``sinewy convert hero --clips walk.glb ... -o hero.snw``: the clips of animation-only files
on the character's skeleton by node name, named after their files (or renamed), with the
character nodes a clip lacks and rest poses that differ reported per clip."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gltf_build import Builder
from sinewy.anim.cli import find_clip, pose_asset
from sinewy.core.assets import load_asset
from sinewy.offline.merge import convert_with_clips

QUAD = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)


def _skeleton(b: Builder, *, hip_at: float = 1.0, spine: bool = True) -> dict[str, int]:
    nodes = {"root": b.add("nodes", {"name": "root"}),
             "hip": b.add("nodes", {"name": "hip", "translation": [0, hip_at, 0]})}
    b.json["nodes"][nodes["root"]]["children"] = [nodes["hip"]]
    if spine:
        nodes["spine"] = b.add("nodes", {"name": "spine", "translation": [0, 0.5, 0]})
        b.json["nodes"][nodes["hip"]]["children"] = [nodes["spine"]]
    b.json["scenes"], b.json["scene"] = [{"nodes": [nodes["root"]]}], 0
    return nodes


def _character(path: Path) -> Path:
    b = Builder()
    nodes = _skeleton(b)
    attributes = {"POSITION": b.accessor(QUAD, minmax=True),
                  "NORMAL": b.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32))}
    b.add("meshes", {"primitives": [{"attributes": attributes,
                                     "indices": b.accessor(np.array([0, 1, 2, 0, 2, 3],
                                                                    np.uint16))}]})
    b.json["nodes"][nodes["spine"]]["mesh"] = 0
    return b.glb(path)


def _motion(path: Path, angle: float, *, hip_at: float = 1.0, spine: bool = False) -> Path:
    """An animation-only file: hip turns about y by ``angle`` over one second."""
    b = Builder()
    nodes = _skeleton(b, hip_at=hip_at, spine=spine)
    times = b.accessor(np.array([0.0, 1.0], np.float32), minmax=True)
    turn = [0.0, math.sin(angle / 2), 0.0, math.cos(angle / 2)]
    values = b.accessor(np.array([[0, 0, 0, 1], turn], np.float32))
    b.add("animations", {"name": "Armature|mixamo.com",
                         "samplers": [{"input": times, "output": values}],
                         "channels": [{"sampler": 0, "target": {"node": nodes["hip"],
                                                                "path": "rotation"}}]})
    return b.glb(path)


def test_clips_join_the_character(tmp_path: Path) -> None:
    hero = _character(tmp_path / "hero.glb")
    walk = _motion(tmp_path / "walk.glb", math.pi / 2)
    run = _motion(tmp_path / "run.glb", -math.pi / 3, hip_at=1.2)
    out = tmp_path / "hero.snw"
    report = convert_with_clips(hero, out, [walk, run], max_error_mm=0.0, quantise=False)
    asset = load_asset(out)
    assert [c.name for c in asset.clips] == ["walk", "run"]
    merged = {r["clip"]: r for r in report["merged_clips"]}
    assert merged["walk"]["missing_nodes"] == ["spine"] == merged["run"]["missing_nodes"]
    assert merged["walk"]["rest_differences"] == []
    assert merged["run"]["rest_differences"] == ["hip (translation 0.2)"]
    # Half way through walk: hip (1 up, as the clip's file has it) turned by pi/4 about y; the
    # quad sits on spine, which walk lacks: held at the character's rest, 0.5 above the hip.
    clip = find_clip(asset, "walk")
    ours = pose_asset(asset, clip, 0.5)[0].astype(np.float64)
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    turn = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    expected = QUAD @ turn.T + [0, 1.5, 0]
    np.testing.assert_allclose(ours, expected, atol=1e-5)


def test_renamed_and_refused(tmp_path: Path) -> None:
    hero = _character(tmp_path / "hero.glb")
    walk = _motion(tmp_path / "walk.glb", 1.0)
    report = convert_with_clips(hero, tmp_path / "a.snw", [walk], clip_names=["Stroll"])
    assert [c.name for c in load_asset(tmp_path / "a.snw").clips] == ["Stroll"]
    assert report["merged_clips"][0]["clip"] == "Stroll"
    sinewy = Path(sys.executable).parent / "sinewy"
    done = subprocess.run([str(sinewy), "convert", str(hero), "--clips", str(walk),
                           str(walk), "-o", str(tmp_path / "b.snw")], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 1 and "taken" in done.stderr and done.stderr.count("\n") == 1
    done = subprocess.run([str(sinewy), "convert", str(hero), "--clips", str(walk),
                           "--clip-name", "Walk", "-o", str(tmp_path / "c.snw")],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "spine" in done.stderr  # the missing node, reported
    assert [c.name for c in load_asset(tmp_path / "c.snw").clips] == ["Walk"]


@pytest.mark.skipif(not (Path(__file__).resolve().parents[2].parent / "shared" / "assets" /
                         "gltf" / "threejs" / "Soldier.glb").is_file(),
                    reason="shared glTF files not found")
def test_soldier_clips_onto_itself(tmp_path: Path) -> None:
    soldier = (Path(__file__).resolve().parents[2].parent / "shared" / "assets" / "gltf" /
               "threejs" / "Soldier.glb")
    report = convert_with_clips(soldier, tmp_path / "s.snw", [soldier],
                                clip_names=["again"], max_error_mm=0.0, quantise=False)
    asset = load_asset(tmp_path / "s.snw")
    names = [c.name for c in asset.clips]
    assert names[:4] == ["Idle", "Run", "TPose", "Walk"] and names[4:] == [
        "again/Idle", "again/Run", "again/TPose", "again/Walk"]
    assert report["merged_clips"][0]["missing_nodes"] == []
    # The same file's Walk merged by name plays exactly as its own.
    ours = pose_asset(asset, find_clip(asset, "again/Walk"), 0.4)
    theirs = pose_asset(asset, find_clip(asset, "Walk"), 0.4)
    for a, b in zip(ours, theirs, strict=True):
        np.testing.assert_allclose(a, b, atol=1e-6)


def test_cut_out_of_a_take(tmp_path: Path) -> None:
    hero = _character(tmp_path / "hero.glb")
    take = _motion(tmp_path / "take.glb", math.pi)  # hip turns pi over 1 s (keys at 0, 1)
    report = convert_with_clips(hero, tmp_path / "cut.snw", [take],
                                cuts=["early=take:6-12", "late=take:18-24"],
                                max_error_mm=0.0, quantise=False)
    asset = load_asset(tmp_path / "cut.snw")
    assert [c.name for c in asset.clips] == ["early", "late"]  # the take itself is dropped
    assert report["merged_clips"][0]["clip"] == "take"
    early, late = asset.clips
    rate = early.sample_rate
    assert math.isclose(early.duration, 6 / rate) and math.isclose(late.start_time, 18 / rate)
    # Each cut's time 0 is its first frame of the take: the hip turned by pi * frame / rate.
    for clip, frame in ((early, 6), (late, 18)):
        angle = math.pi * frame / rate
        c, s = math.cos(angle), math.sin(angle)
        expected = QUAD @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]).T + [0, 1.5, 0]
        np.testing.assert_allclose(pose_asset(asset, clip, 0.0)[0], expected, atol=1e-5)


@pytest.mark.parametrize(("cut", "expected"), [("x=take:5", "NAME=CLIP:FIRST-LAST"),
                                               ("x=take:9-3", "FIRST < LAST"),
                                               ("x=nothing:0-3", "'nothing' names 0"),
                                               ("x=take:0-9999", "past the end")])
def test_bad_cuts(tmp_path: Path, cut: str, expected: str) -> None:
    from sinewy.offline.errors import ConvertError

    hero = _character(tmp_path / "hero.glb")
    take = _motion(tmp_path / "take.glb", 1.0)
    with pytest.raises(ConvertError, match=expected):
        convert_with_clips(hero, tmp_path / "bad.snw", [take], cuts=[cut])
    assert not (tmp_path / "bad.snw").exists()


def test_a_manifest(tmp_path: Path) -> None:
    _character(tmp_path / "hero.glb")
    (tmp_path / "motions").mkdir()
    _motion(tmp_path / "motions" / "walk.glb", 1.0)
    _motion(tmp_path / "motions" / "take.glb", 2.0)
    manifest = tmp_path / "hero.toml"
    manifest.write_text('character = "hero.glb"\noutput = "out/hero.snw"\n'
                        '[[clips]]\nfile = "motions/walk.glb"\nname = "Walk"\n'
                        '[[clips]]\nfile = "motions/take.glb"\nname = "Take"\n'
                        '[[cuts]]\nname = "wave"\nclip = "Take"\nfirst = 0\nlast = 12\n')
    sinewy = Path(sys.executable).parent / "sinewy"
    done = subprocess.run([str(sinewy), "convert", "--manifest", str(manifest)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert [c.name for c in load_asset(tmp_path / "out" / "hero.snw").clips] == ["Walk",
                                                                               "wave"]
    manifest.write_text('character = "hero.glb"\noutput = "x.snw"\n[[cuts]]\nname = "w"\n'
                        'clip = "Take"\nfirst = "0"\nlast = 3\n')
    done = subprocess.run([str(sinewy), "convert", "--manifest", str(manifest)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and "cuts[0].first" in done.stderr
    assert done.stderr.count("\n") == 1
