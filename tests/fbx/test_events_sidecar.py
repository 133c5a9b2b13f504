"""Clip events from a sidecar TOML beside the FBX: read by the converter, stored in the .snw
(sections 120-121), played back as App-free player events; editing the sidecar converts again;
a bad sidecar is one line naming the file and the field."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from sinewy.anim import Animator
from sinewy.anim.graph import ClipNode, Graph
from sinewy.anim.player import GraphPlayer
from sinewy.core.assets import load_asset
from sinewy.fbx.convert import convert_file
from sinewy.offline.errors import ConvertError

SAUSAGE = "ufbx/blender_279_sausage_7400_binary.fbx"


@pytest.fixture
def source(fbx_dir: Path, tmp_path: Path) -> Path:
    copy = tmp_path / "sausage.fbx"
    shutil.copyfile(fbx_dir / SAUSAGE, copy)
    return copy


def test_sidecar_events_are_stored_and_sent(source: Path, tmp_path: Path) -> None:
    (tmp_path / "sausage.events.toml").write_text(
        '[Spin]\nhalf = 0.5\nstart = 0.0\n\n[wiggle]  # a unique part of the name, any case\n'
        'shake = 0.25\n')
    out = tmp_path / "sausage.snw"
    convert_file(source, out)
    asset = load_asset(out)
    clips = {clip.name: clip for clip in asset.clips}
    spin = next(c for name, c in clips.items() if "Spin" in name)
    wiggle = next(c for name, c in clips.items() if "Wiggle" in name)
    assert spin.event_names == ["start", "half"]
    np.testing.assert_array_equal(spin.event_times, [0.0, 0.5])
    assert wiggle.event_names == ["shake"] and wiggle.event_times.tolist() == [0.25]
    assert all(not c.event_names for c in clips.values() if c not in (spin, wiggle))
    # played: crossing 0.5 s of the spin sends 'half' once
    animator = Animator.for_asset(asset)
    player = GraphPlayer(Graph(ClipNode(spin.name)), [animator])
    sent = []
    for _ in range(20):
        player.advance(1 / 30)
        sent += [(e.name, e.count) for e in player.events]
    assert sent == [("half", 1)]


def test_editing_the_sidecar_converts_again(source: Path, tmp_path: Path) -> None:
    sidecar = tmp_path / "sausage.events.toml"
    sidecar.write_text("[Spin]\na = 0.1\n")
    out = tmp_path / "sausage.snw"
    convert_file(source, out, use_cache=True)
    assert convert_file(source, out, use_cache=True)["cached"]
    sidecar.write_text("[Spin]\na = 0.2\n")
    assert not convert_file(source, out, use_cache=True)["cached"]
    spin = next(c for c in load_asset(out).clips if "Spin" in c.name)
    assert spin.event_times.tolist() == [0.2]


@pytest.mark.parametrize(("text", "message"), [
    ("[Jump]\na = 0.1\n", "[Jump] matches no clip"),
    ("[Spin]\na = 99.0\n", "Spin.a: 99.0 s, expected 0.."),
    ('[Spin]\na = "soon"\n', "Spin.a: expected seconds, got 'soon'"),
    ("[Spin]\na = nan\n", "Spin.a: expected seconds, got nan"),
    ("[Spin\n", "not a TOML file"),
    ("Spin = 3\n", "Spin: expected a table of event = seconds"),
])
def test_a_bad_sidecar_is_one_line(source: Path, tmp_path: Path, text: str,
                                   message: str) -> None:
    sidecar = tmp_path / "sausage.events.toml"
    sidecar.write_text(text)
    with pytest.raises(ConvertError) as caught:
        convert_file(source, tmp_path / "out.snw")
    assert message in str(caught.value) and str(sidecar) in str(caught.value)
    assert "\n" not in str(caught.value)
    assert not (tmp_path / "out.snw").exists()


def test_a_linked_sidecar_is_refused(source: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "events.toml").write_text("[Spin]\na = 0.1\n")
    (tmp_path / "sausage.events.toml").symlink_to(elsewhere / "events.toml")
    with pytest.raises(ConvertError, match="not a link"):
        convert_file(source, tmp_path / "out.snw")
