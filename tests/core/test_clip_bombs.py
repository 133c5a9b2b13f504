"""Clip tracks cannot amplify: keys stored in no bits (every frame keyed, delta coded with all
widths zero) decode to 16+ bytes each, so the keys all clips decode are bounded by the file's
size (as the text its string references decode is) and a file past that is refused at load,
naming it, before any key is decoded."""

from __future__ import annotations

import tracemalloc
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from sinewy.core.assets import AssetFormatError, Clip, load_asset, write_asset
from sinewy.core.assets.clipcodec import DELTA1, EVERY, SEGMENT, pack_format
from sinewy.core.assets.layout import MAX_FRAMES, TRACK_RECORD
from sinewy.core.assets.reader import KEY_SLACK
from sinewy.core.assets.synthetic import synthetic_asset


def zero_width_clip(nodes: int, frames: int) -> Clip:
    """A translation and a scale track per node, every frame a key, all residual widths 0:
    the tracks need widths (3 per segment of 16 keys) and no stream bits at all."""
    records = np.zeros(2 * nodes, TRACK_RECORD)
    records["node"] = np.repeat(np.arange(nodes), 2)
    records["channel"] = np.tile([0, 2], nodes)
    records["format"] = pack_format(0, DELTA1, EVERY)
    records["step"] = 96
    segments = -(-(frames - 1) // SEGMENT)
    widths = np.zeros(len(records) * 3 * (1 + segments), np.uint8)
    return Clip("bomb", duration=(frames - 1) / 30, sample_rate=30.0, source_fps=30.0,
                start_time=0.0, frames=frames, tracks=records, widths=widths,
                bits=np.zeros(0, np.uint8))


def test_a_clip_that_decodes_to_more_keys_than_the_file_may_is_refused(tmp_path: Path) -> None:
    base = synthetic_asset(bones=40, clips=1, keys=200, seed=1)
    clip = zero_width_clip(len(base.nodes), MAX_FRAMES)
    keys = 2 * len(base.nodes) * MAX_FRAMES
    path = tmp_path / "bomb.snw"
    write_asset(path, replace(base, clips=[clip]))
    size = path.stat().st_size
    assert keys > size + KEY_SLACK  # the file holds many keys per byte
    tracemalloc.start()
    try:
        with pytest.raises(AssetFormatError) as error:
            load_asset(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    message = str(error.value)
    assert message.startswith(f"{path}: ") and f"{keys} keys" in message
    assert peak < 64 << 20  # refused before decoding (decoding takes 200+ bytes a key)


def test_a_clip_within_the_bound_loads_and_decodes(tmp_path: Path) -> None:
    base = synthetic_asset(bones=4, clips=1, keys=200, seed=1)
    clip = zero_width_clip(len(base.nodes), 1000)
    path = tmp_path / "ok.snw"
    write_asset(path, replace(base, clips=[clip]))
    (loaded,) = load_asset(path).clips
    keys = loaded.decode()
    assert len(keys.values) == 2 * len(base.nodes) * 1000
    np.testing.assert_array_equal(keys.values[:, :3], 0)  # zero codes: no motion
