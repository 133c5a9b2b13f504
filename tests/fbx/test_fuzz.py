"""Mutated shared FBX files: every case is a clean result or a clean one-line error, and the
calling process survives. The reader runs in one persistent child, restarted whenever a case
kills it, so each case stays isolated from the caller (and a crash costs only a restart)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from campaign import cases
from campaign import seed as campaign_seed
from sinewy.core.assets import load_asset
from sinewy.fbx.convert import convert_file
from sinewy.fbx.errors import FbxError
from sinewy.offline.worker import IsolatedWorker

SEED = 20261212
SOURCES = [
    "ufbx/maya_cube_7100_binary.fbx", "ufbx/max2009_cube_anim_5800_binary.fbx",
    "assimp/box.fbx", "ufbx/maya_pivots_7500_ascii.fbx", "ufbx/maya_child_pivots_7700_ascii.fbx",
    "ufbx/maya_game_sausage_7500_binary_combined.fbx", "ufbx/max7_skin_5000_binary.fbx",
    "ufbx/blender_279_sausage_6100_ascii.fbx", "assimp/huesitos.fbx",
]
_NUMBER = re.compile(rb"-?\d+(\.\d+)?(e-?\d+)?")
_ODD_NUMBERS = [b"0", b"-1", b"1e30", b"-1e308", b"nan", b"inf", b"4294967295", b"99999999",
                b"0.0000001", b"-0"]


def mutate(data: bytes, kind: int, rng: np.random.Generator) -> bytes:
    """One deterministic mutation of ``data``: truncate, flip, overwrite, splice or renumber."""
    out = bytearray(data)
    size = len(out)
    if kind == 0:
        return bytes(out[: int(rng.integers(0, size))])
    if kind == 1:
        for _ in range(int(rng.integers(1, 16))):
            out[int(rng.integers(0, size))] ^= 1 << int(rng.integers(0, 8))
        return bytes(out)
    if kind == 2:
        at, count = int(rng.integers(0, size)), int(rng.integers(1, 64))
        out[at:at + count] = rng.bytes(count)
        return bytes(out)
    if kind == 3:
        at, source, count = (int(rng.integers(0, size)), int(rng.integers(0, size)),
                             int(rng.integers(1, 512)))
        out[at:at] = out[source:source + count]
        return bytes(out)
    numbers = list(_NUMBER.finditer(data))  # ASCII: odd values where numbers were
    if not numbers:
        return mutate(data, 1, rng)
    picked = sorted({int(i) for i in rng.integers(0, len(numbers), size=int(rng.integers(1, 6)))})
    for index in reversed(picked):  # from the end, so earlier offsets stay valid
        match = numbers[index]
        out[match.start():match.end()] = _ODD_NUMBERS[int(rng.integers(0, len(_ODD_NUMBERS)))]
    return bytes(out)


def run_cases(fbx_dir: Path, tmp_path: Path, count: int, seed: int = SEED) -> dict[str, int]:
    sources = [(fbx_dir / name).read_bytes() for name in SOURCES]
    rng = np.random.default_rng(seed)
    outcome = {"converted": 0, "error": 0, "crashed": 0}
    with IsolatedWorker() as worker:
        for case in range(count):
            data = sources[case % len(sources)]
            kind = (case // len(sources)) % 5
            src = tmp_path / f"case{case}.fbx"
            src.write_bytes(mutate(data, kind, rng))
            dst = tmp_path / f"case{case}.snw"
            try:
                convert_file(src, dst, worker=worker)
            except FbxError as error:
                message = str(error)
                assert message.startswith(f"{src}: ") and "\n" not in message, message
                assert not dst.exists()
                died = "reader crashed" in message or "reader timed out" in message
                outcome["crashed" if died else "error"] += 1
            else:
                load_asset(dst)  # what was written reads back and validates
                outcome["converted"] += 1
            src.unlink()
            dst.unlink(missing_ok=True)
        assert worker.starts == outcome["crashed"] + 1  # a fresh child after each death
    return outcome


def test_mutated_files_fail_cleanly(fbx_dir: Path, tmp_path: Path) -> None:
    outcome = run_cases(fbx_dir, tmp_path, 240)
    assert sum(outcome.values()) == 240
    assert outcome["converted"] > 10 and outcome["error"] > 100, outcome


@pytest.mark.slow
def test_mutated_files_fail_cleanly_long(fbx_dir: Path, tmp_path: Path) -> None:
    count = cases(4000, 60)
    outcome = run_cases(fbx_dir, tmp_path, count, seed=campaign_seed(1))
    assert sum(outcome.values()) == count
