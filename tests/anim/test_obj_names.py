"""``sinewy-anim pose -o OUT.obj``: names from the file (node names, the source name) cannot
inject OBJ lines or split a group name; they are written percent-escaped, and decode back. A
file whose ``source_to_engine`` cannot be inverted is one clear error, not a traceback."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pytest
from sinewy.anim.cli import main
from sinewy.core.assets import write_asset
from sinewy.core.assets.synthetic import synthetic_asset

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))  # the asset test helpers
from asset_forgery import replace_metadata, section

NAMES = ["bad\nv 1 2 3\nmtllib evil.mtl\nf 1 1 1", "two words\tand a tab", "#not a comment",
         "line\\", "carriage\rreturn", "form\x0cfeed\x0bvertical", "unicode\u2028line\x85next",
         "per%20cent", "Kopf ÄÖ 頭", "\x00nul", ""]


def _parse_obj(text: str) -> tuple[list[str], int, np.ndarray]:
    """(group names, vertex count, faces as 1-based indices) of an OBJ, by its statements."""
    groups, vertices, faces = [], 0, []
    for line in text.split("\n")[:-1]:
        keyword, _, rest = line.partition(" ")
        assert keyword in ("#", "g", "v", "f"), repr(line)
        if keyword == "g":
            assert " " not in rest, repr(line)  # one group name
            groups.append(unquote(rest, errors="strict"))
        elif keyword == "v":
            assert len([float(x) for x in rest.split(" ")]) == 3
            vertices += 1
        elif keyword == "f":
            faces.append([int(x) for x in rest.split(" ")])
    return groups, vertices, np.array(faces)


@pytest.mark.parametrize("name", NAMES)
def test_names_cannot_inject_obj_lines(tmp_path: Path, name: str) -> None:
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    mesh = asset.meshes[0]
    asset.nodes.names[mesh.node] = name
    asset.metadata["source"] = f"{name}.fbx\nv 9 9 9"
    snw, out = tmp_path / "named.snw", tmp_path / "named.obj"
    write_asset(snw, asset)
    assert main(["pose", str(snw), "--rest", "-o", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert text.splitlines() == text.split("\n")[:-1]  # no other line break anywhere
    groups, vertices, faces = _parse_obj(text)
    assert groups == [name]
    assert vertices == len(mesh.positions)
    assert faces.shape == (len(mesh.indices) // 3, 3) and faces.max() == vertices
    np.testing.assert_array_equal(faces - 1, np.asarray(mesh.indices).reshape(-1, 3))
    comment = text.split("\n")[0]
    assert comment.startswith("# sinewy-anim: ") and unquote(comment[15:]) == \
        asset.metadata["source"]


def test_a_singular_source_to_engine_is_one_clear_error(tmp_path: Path, capsys) -> None:
    """``--source-space`` inverts source_to_engine: a zero matrix in a forged file was a
    LinAlgError traceback; the reader refuses it now."""
    asset = synthetic_asset(vertices=16, bones=3, keys=20, clips=1)
    asset.metadata["pad"] = "x" * 200
    snw = tmp_path / "zero.snw"
    write_asset(snw, asset)
    data = bytearray(snw.read_bytes())
    metadata = json.loads(data[slice(*_span(data, 2))]) | {"pad": ""}  # kind 2: metadata
    metadata["source_to_engine"] = np.zeros((4, 4)).tolist()
    snw.write_bytes(replace_metadata(data, json.dumps(metadata).encode()))
    out = tmp_path / "zero.obj"
    assert main(["pose", str(snw), "--rest", "--source-space", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "source_to_engine: not invertible" in err
    assert not out.exists()


def _span(data: bytearray, kind: int) -> tuple[int, int]:
    row = section(data, kind)
    return int(row["offset"]), int(row["offset"]) + int(row["size"])
