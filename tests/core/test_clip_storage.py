"""Clip track storage (kinds 80-82): a stream written by hand from docs/format.md decodes as the
doc says, every layout, coding and key mode round-trips, the quantisation error stays within its
bound, and inconsistent storage is refused naming the array."""

from __future__ import annotations

import numpy as np
import pytest
from asset_forgery import forge
from hypothesis import given, settings
from hypothesis import strategies as st
from sinewy.core.assets import (
    ROTATION,
    SCALE,
    TRANSLATION,
    AssetFormatError,
    Clip,
    load_asset,
    write_asset,
)
from sinewy.core.assets.clipcodec import (
    RAW,
    TrackData,
    encode_tracks,
    pack_format,
    storage_layout,
    unzigzag,
    zigzag,
)
from sinewy.core.assets.layout import LAYOUT_HASH, TRACK_RECORD, VERSION
from sinewy.core.assets.quantise import FOUR, dequantise, quantise, step_size, value_width
from sinewy.core.assets.synthetic import synthetic_asset
from sinewy.core.tracks import DecodedClip


def _clip(records: np.ndarray, widths, bits, frames: int) -> Clip:
    return Clip("walk", (frames - 1) / 30.0, 30.0, 30.0, 0.0, frames, records,
                np.asarray(widths, np.uint8), np.asarray(bits, np.uint8))


def _bits(fields: list[tuple[int, int]]) -> np.ndarray:
    """Bytes of (value, width) fields one after another, little-endian bit order, by hand."""
    number, at = 0, 0
    for value, width in fields:
        assert 0 <= value < 1 << max(width, 0) or value == width == 0
        number |= value << at
        at += width
    return np.frombuffer(number.to_bytes(-(-at // 8), "little"), np.uint8)


def test_a_stream_written_from_the_doc_decodes_as_it_says() -> None:
    """One translation track, 3 keys at every frame, first differences, step 8 (a grid of
    1/2): codes (5, -1, 0), (6, -1, 2), (8, 0, 2); a scale track, one key at frame 0, step 0."""
    records = np.zeros(2, TRACK_RECORD)
    records[0] = (4, TRANSLATION, pack_format(0, 1, 0), 8)
    records[1] = (2, SCALE, pack_format(0, 1, 2), 0)
    # zigzag: 5 -> 10, -1 -> 1, 0 -> 0; residuals (1, 0, 2) -> (2, 0, 4), (2, 1, 0) -> (4, 2, 0)
    widths = [4, 1, 0, 3, 2, 3, 2, 0, 1]  # track 0: first codes, one segment; track 1: first
    heads = [(10, 4), (1, 1), (0, 0), (2, 2), (0, 0), (1, 1)]  # scale codes (1, 0, -1)
    rows = [(2, 3), (0, 2), (4, 3), (4, 3), (2, 2), (0, 3)]
    clip = _clip(records, widths, _bits(heads + rows), frames=3)
    keys = clip.decode()
    np.testing.assert_array_equal(keys.key_offset, [0, 3, 4])
    np.testing.assert_array_equal(keys.frames, [0, 1, 2, 0])
    np.testing.assert_array_equal(keys.values[:3, :3], [[2.5, -0.5, 0], [3, -0.5, 1], [4, 0, 1]])
    np.testing.assert_array_equal(keys.values[3, :3], [1, 0, -1])
    assert (keys.node.tolist(), keys.channel.tolist()) == ([4, 2], [TRANSLATION, SCALE])
    tracks = [TrackData(4, TRANSLATION, 0, 1, 8, np.arange(3), [[5, -1, 0], [6, -1, 2], [8, 0, 2]]),
              TrackData(2, SCALE, 0, 1, 0, np.zeros(1, int), [[1, 0, -1]])]
    again = encode_tracks(tracks, 3)
    for got, want in zip(again, (records, widths, clip.bits), strict=True):
        np.testing.assert_array_equal(got, want)


def test_key_sets_and_float_values_as_the_doc_says() -> None:
    """A rotation of float32 values at frames 1 and 4 of 6: the key set's 6 bits, then 2 keys
    of 4 x 32 bits."""
    records = np.zeros(1, TRACK_RECORD)
    records[0] = (0, ROTATION, pack_format(FOUR, RAW, 1), 0)
    values = np.float32([[0, 0, 0.6, 0.8], [0.28, 0.96, 0, 0]])
    floats = [(int(v), 32) for v in values.view(np.uint32).ravel()]
    clip = _clip(records, [], _bits([(0b010010, 6), *floats]), frames=6)
    keys = clip.decode()
    np.testing.assert_array_equal(keys.frames, [1, 4])
    np.testing.assert_array_equal(keys.values, values)


def test_second_and_third_differences_sum_back() -> None:
    codes = np.array([[3, 0, 0], [5, 1, 0], [9, 1, 7], [14, -2, 7], [14, -2, 8]])
    for order in (1, 2, 3):
        records, widths, bits = encode_tracks(
            [TrackData(0, TRANSLATION, 0, order, 0, np.arange(5), codes)], 5)
        np.testing.assert_array_equal(_clip(records, widths, bits, 5).decode().values[:, :3],
                                      codes)
    x = np.array([0, 1, -1, 2, -2, 2**40, -(2**40)])
    np.testing.assert_array_equal(zigzag(x), [0, 2, 1, 4, 3, 2**41, 2**41 - 1])
    np.testing.assert_array_equal(unzigzag(zigzag(x)), x)


@st.composite
def tracks(draw) -> tuple[list[TrackData], list[np.ndarray], int]:
    """Random tracks of every channel, layout, coding and key mode, with the values each must
    decode to (from ``dequantise`` of its codes, or its float32 values)."""
    frames = draw(st.integers(1, 70))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    out, expected = [], []
    for node in range(draw(st.integers(0, 6))):
        channel = int(rng.integers(0, 3))
        mode = int(rng.integers(0, 3))
        keys = (np.arange(frames) if mode == 0 else np.zeros(1, int) if mode == 2 else
                np.sort(rng.choice(frames, int(rng.integers(1, frames + 1)), replace=False)))
        coding = int(rng.integers(0, 4))
        layout = (FOUR if coding == RAW else int(rng.integers(0, 5))) if channel == ROTATION else 0
        if channel == ROTATION:
            v = rng.normal(size=(len(keys), 4))
            v /= np.linalg.norm(v, axis=1, keepdims=True)
        else:
            v = np.cumsum(rng.normal(size=(len(keys), 3)), axis=0) * 10 ** rng.uniform(-3, 3)
        want = np.zeros((len(keys), 4), np.float32)
        if coding == RAW:
            want[:, :v.shape[1]] = v
            out.append(TrackData(node, channel, layout, RAW, 0, keys, v.astype(np.float32)))
        else:
            step = int(rng.integers(0, 160))
            codes = quantise(v, channel, layout, step)
            full = np.zeros((len(keys), 4), np.int64)
            full[:, :codes.shape[1]] = codes
            if channel == ROTATION and not np.any(full, axis=1).all():
                continue  # a zero four-component code: no rotation (refused, tested below)
            want = dequantise(full, channel, layout, step)
            out.append(TrackData(node, channel, layout, coding, step, keys, codes))
        expected.append((keys, want))
    return out, expected, frames


@settings(max_examples=60, deadline=None)
@given(tracks())
def test_every_layout_coding_and_key_mode_round_trips(case) -> None:
    stored, expected, frames = case
    clip = _clip(*encode_tracks(stored, frames), frames=frames)
    keys = clip.decode()
    for k, (frames_k, values) in enumerate(expected):
        rows = slice(int(keys.key_offset[k]), int(keys.key_offset[k + 1]))
        np.testing.assert_array_equal(keys.frames[rows], frames_k)
        np.testing.assert_array_equal(keys.values[rows], values)
    decoded = DecodedClip.from_clip(clip)
    for channel in decoded.channels:  # the runtime's packing of the same keys
        for row, node in enumerate(channel.nodes):
            k = next(i for i, t in enumerate(stored) if t.node == node
                     and t.channel == channel.channel)
            span = slice(channel.start[row], channel.end[row])
            np.testing.assert_array_equal(channel.frames[span], expected[k][0])
            np.testing.assert_array_equal(channel.values[span],
                                          expected[k][1][:, :channel.values.shape[1]])


def test_quantisation_error_is_within_half_a_step_per_component() -> None:
    rng = np.random.default_rng(4)
    q = rng.normal(size=(4000, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    v = rng.normal(scale=5, size=(4000, 3))
    for step in (40, 96, 150):
        delta = step_size(step)
        back = dequantise(np.c_[quantise(v, TRANSLATION, 0, step), np.zeros(4000, int)],
                          TRANSLATION, 0, step)[:, :3]
        assert np.abs(back - v).max() <= delta / 2 * (1 + 1e-6) + 1e-6 * np.abs(v).max()
        for layout in range(5):
            codes = quantise(q, ROTATION, layout, step)
            full = np.zeros((len(q), 4), np.int64)
            full[:, :value_width(ROTATION, layout)] = codes
            back = dequantise(full, ROTATION, layout, step).astype(np.float64)
            np.testing.assert_allclose(np.linalg.norm(back, axis=1), 1, atol=1e-6)
            if layout < FOUR:  # the dropped component is rebuilt non-negative
                assert (back[:, layout] >= 0).all()
                good = np.abs(q[:, layout]) > 0.5  # well conditioned: error near the grid's
                gap = np.minimum(np.linalg.norm(back - q, axis=1),
                                 np.linalg.norm(back + q, axis=1))
                assert gap[good].max() <= 2.5 * delta


@pytest.mark.parametrize(("field", "change", "message"), [
    ("widths", lambda c: c.widths[:-1], r"^\d+ entries, the tracks need \d+"),
    ("widths", lambda c: np.r_[c.widths[:-1], 60].astype(np.uint8), "a width of 60 bits"),
    ("bits", lambda c: c.bits[:-1], r"^\d+ bytes, the tracks need \d+"),
    ("bits", lambda c: np.r_[c.bits, 0].astype(np.uint8), r"^\d+ bytes, the tracks need"),
    ("frames", lambda c: 0, r"^0, expected 1\.\.65536"),
    ("frames", lambda c: 70000, r"^70000, expected 1\.\.65536"),
    ("tracks", lambda c: _with(c.tracks, format=0x80), "format byte"),
    ("tracks", lambda c: _with(c.tracks, channel=3), "format byte"),
    ("tracks", lambda c: _with(c.tracks, format=pack_format(5, 1, 0)), "format byte"),
    ("tracks", lambda c: _with(c.tracks, format=pack_format(0, RAW, 0), channel=ROTATION),
     "must keep all four"),
])
def test_inconsistent_storage_is_refused_naming_the_array(field: str, change,
                                                          message: str) -> None:
    stored = [TrackData(0, ROTATION, 1, 2, 90, np.arange(20),
                        quantise(np.tile([0.1, 0.7, 0.1, 0.7], (20, 1)), ROTATION, 1, 90)),
              TrackData(1, SCALE, 0, 3, 90, np.arange(20), np.arange(60).reshape(20, 3))]
    clip = _clip(*encode_tracks(stored, 20), frames=20)
    setattr(clip, field, change(clip))
    with pytest.raises(AssetFormatError, match=message) as error:
        storage_layout(clip)
    assert error.value.field == field


def _with(records: np.ndarray, **fields: int) -> np.ndarray:
    out = records.copy()
    for name, value in fields.items():
        out[name][0] = value
    return out


def test_values_no_track_may_hold_are_refused_when_decoded() -> None:
    nan = TrackData(3, TRANSLATION, 0, RAW, 0, np.zeros(1, int), np.float32([[0, np.nan, 0]]))
    zero = TrackData(3, ROTATION, FOUR, 1, 50, np.zeros(1, int), np.zeros((1, 4), int))
    for track in (nan, zero):
        clip = _clip(*encode_tracks([track], 1), frames=1)
        with pytest.raises(AssetFormatError, match=r"clip 'walk': track 0: a key value is not "
                           r"finite or a rotation is zero"):
            clip.decode()


def test_codes_too_wide_are_refused_by_the_encoder() -> None:
    with pytest.raises(ValueError, match="more than 56 bits"):
        encode_tracks([TrackData(0, TRANSLATION, 0, 1, 0, np.arange(2),
                                 np.array([[0, 0, 0], [2**58, 0, 0]]))], 2)
    with pytest.raises(ValueError, match=r"\(2, 3\) values for 2 keys of width 4"):
        encode_tracks([TrackData(0, ROTATION, FOUR, 1, 0, np.arange(2), np.zeros((2, 3)))], 2)


@pytest.mark.parametrize(("version", "layout"), [(2, 0xDE6A08A5EFD32124),
                                               (3, 0xFB8ADD76AFC8CAA2)])
def test_an_older_file_is_refused_with_both_versions_and_the_command(tmp_path, version,
                                                                     layout) -> None:
    """A file of a previous format (version 2 or 3, its layout hash) is refused, naming both
    versions and how to convert the source again."""
    path = tmp_path / "old.snw"
    write_asset(path, synthetic_asset(vertices=50, bones=3, keys=40, clips=1))
    data = bytearray(path.read_bytes())
    data[8:12] = version.to_bytes(4, "little")
    data[16:24] = layout.to_bytes(8, "little")
    path.write_bytes(forge(data))
    with pytest.raises(AssetFormatError, match=(
            rf"old\.snw: file has format version {version} layout {layout:#018x}; this reader "
            rf"reads version {VERSION} layout {LAYOUT_HASH:#018x}: convert the source again "
            r"with `sinewy convert synthetic\.fbx -o .*old\.snw`")):
        load_asset(path)


def test_a_hand_written_stream_decodes_to_its_known_codes() -> None:
    """One translation track of 18 keys (every frame), codes as first differences at step 8
    (a code is worth 2**-1), every bit placed here by hand from docs/format.md: so the segment
    length (16 residual rows), the width and zigzag rules and the field order are pinned (a
    segment of 8 would read 3 segments of widths, not 2, and fail).

    First key: codes (3, -2, 0), zigzag (6, 3, 0), widths (3, 2, 0). Segment 0, residuals 1-16:
    (+1, -1, 0) each, zigzag (2, 1, 0), widths (2, 1, 0). Segment 1, residual 17: (+5, 0, -3),
    zigzag (10, 0, 5), widths (4, 0, 3)."""
    from sinewy.core.assets.clipcodec import decode_clip
    from sinewy.core.assets.layout import TRACK_RECORD
    from sinewy.core.assets.model import Clip

    fields = [(6, 3), (3, 2)] + [(2, 2), (1, 1)] * 16 + [(10, 4), (5, 3)]  # (value, bits)
    bits = [(value >> i) & 1 for value, width in fields for i in range(width)]
    assert len(bits) == 5 + 16 * 3 + 7
    stream = np.packbits(np.array(bits + [0] * (-len(bits) % 8), np.uint8), bitorder="little")
    tracks = np.array([(0, 0, 1 << 3, 8)], TRACK_RECORD)  # node 0, translation, DELTA1, every
    clip = Clip(name="hand", duration=17 / 30, sample_rate=30.0, source_fps=30.0,
                start_time=0.0, frames=18, tracks=tracks,
                widths=np.array([3, 2, 0, 2, 1, 0, 4, 0, 3], np.uint8), bits=stream)
    keys = decode_clip(clip)
    k = np.arange(18)
    codes = np.stack([3 + np.minimum(k, 16) + 5 * (k == 17), -2 - np.minimum(k, 16),
                      -3 * (k == 17)], axis=1)
    assert keys.key_offset.tolist() == [0, 18] and keys.frames.tolist() == k.tolist()
    np.testing.assert_array_equal(keys.values[:, :3], codes * 0.5)


def test_the_codec_numbers_are_part_of_the_layout_hash(monkeypatch) -> None:
    """A reader with another segment length (or coding number) must refuse a file, not read
    its bits in the wrong places."""
    from sinewy.core.assets import layout

    assert layout._layout_hash() == LAYOUT_HASH
    for name, other in (("segment", 8), ("max_width", 48), ("delta1", 3), ("bitset", 2)):
        monkeypatch.setitem(layout.CLIP_CODEC, name, other)
        assert layout._layout_hash() != LAYOUT_HASH, name
        monkeypatch.undo()
