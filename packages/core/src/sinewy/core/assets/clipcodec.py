"""Clip track storage (docs/format.md, Clip tracks): the bit stream behind section kinds 80-82,
written by ``encode_tracks`` and read back whole and vectorised by ``decode_clip``.

A track's keys are every frame of the clip, a set of frames (a bitset of ``frames`` bits) or one
key at frame 0. Its values are float32 verbatim (``RAW``) or quantised codes (``quantise.py``)
stored as their ``order``-th differences (``DELTA1..DELTA3``): the first key's codes whole, then
the residuals of the next keys in segments of ``SEGMENT`` keys, each component of a segment in its
own bit width. Codes and residuals are zigzag integers; the stream is little-endian bit order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import CLIP_CODEC, MAX_FRAMES, TRACK_RECORD
from .model import ROTATION, AssetFormatError, Clip
from .quantise import FOUR, dequantise, value_width

RAW = CLIP_CODEC["raw"]  # coding: float32 values verbatim
# coding: codes as first, second or third differences
DELTA1, DELTA2, DELTA3 = CLIP_CODEC["delta1"], CLIP_CODEC["delta2"], CLIP_CODEC["delta3"]
EVERY, BITSET, SINGLE = CLIP_CODEC["every"], CLIP_CODEC["bitset"], CLIP_CODEC["single"]  # keys
SEGMENT = CLIP_CODEC["segment"]  # residual rows per width
MAX_WIDTH = CLIP_CODEC["max_width"]  # bits of one stored number
_POWERS = np.left_shift(np.uint64(1), np.arange(MAX_WIDTH + 1, dtype=np.uint64))


def pack_format(layout: int, coding: int, keys: int) -> int:
    """The ``format`` byte of a track record."""
    return layout | coding << 3 | keys << 5


def unpack_format(fmt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(layout, coding, key mode) of format bytes."""
    fmt = np.asarray(fmt, dtype=np.intp)
    return fmt & 7, (fmt >> 3) & 3, (fmt >> 5) & 3


@dataclass
class TrackData:
    """One track to store: its keys at ``frames`` (increasing ints in 0..frames-1) with
    ``codes`` (int64 ``(n, width)`` quantised codes for ``DELTA*``) or float32 values
    (``(n, width)``, for ``RAW``; ``step`` is then 0)."""

    node: int
    channel: int
    layout: int
    coding: int
    step: int
    frames: np.ndarray
    codes: np.ndarray


@dataclass(frozen=True)
class ClipKeys:
    """Every track of a clip, decoded: track ``k`` animates channel ``channel[k]`` of node
    ``node[k]`` with keys ``key_offset[k]:key_offset[k+1]`` of ``frames`` (int32 frame numbers)
    and ``values`` (float32 ``(keys, 4)``; translations and scales in the first 3 columns)."""

    node: np.ndarray
    channel: np.ndarray
    key_offset: np.ndarray
    frames: np.ndarray
    values: np.ndarray


class StorageError(AssetFormatError):
    """A clip's track storage is inconsistent, or holds a value no track may; ``field`` names
    the array."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


# ----------------------------------------------------------------------- numbers and widths

def zigzag(x: np.ndarray) -> np.ndarray:
    """Signed ints as unsigned (0, -1, 1, -2, ... -> 0, 1, 2, 3, ...), uint64."""
    x = np.asarray(x, dtype=np.int64)
    return ((x << 1) ^ (x >> 63)).view(np.uint64)


def unzigzag(z: np.ndarray) -> np.ndarray:
    """The inverse of ``zigzag``, int64."""
    z = np.asarray(z, dtype=np.uint64)
    return (z >> np.uint64(1)).view(np.int64) ^ -(z & np.uint64(1)).view(np.int64)


def bit_length(z: np.ndarray) -> np.ndarray:
    """Bits needed to hold unsigned ints (0 for 0); values past ``MAX_WIDTH`` bits give
    ``MAX_WIDTH + 1``."""
    return np.searchsorted(_POWERS, np.asarray(z, dtype=np.uint64), side="right")


def residuals(codes: np.ndarray, order: int) -> np.ndarray:
    """The ``order``-th differences (zero initial state) of codes ``(..., n, w)`` after the first
    key: ``(..., n - 1, w)`` int64. ``order``-fold cumulative sums of ``[0, residuals]`` plus the
    first key give the codes back."""
    x = np.asarray(codes, dtype=np.int64)
    x = x - x[..., :1, :]
    for _ in range(order):
        x = np.diff(x, axis=-2, prepend=0)
    return x[..., 1:, :]


def segment_widths(res: np.ndarray) -> np.ndarray:
    """Per segment of ``SEGMENT`` rows and component, the bit width of residuals
    ``(..., rows, w)``: ``(..., segments, w)``."""
    rows = res.shape[-2]
    segments = -(-rows // SEGMENT)
    z = np.zeros((*res.shape[:-2], segments * SEGMENT, res.shape[-1]), dtype=np.uint64)
    z[..., :rows, :] = zigzag(res)
    z = z.reshape(*res.shape[:-2], segments, SEGMENT, res.shape[-1])
    return bit_length(z.max(axis=-2))


def residual_bits(widths: np.ndarray, rows: int) -> np.ndarray:
    """Stream bits of residuals of ``rows`` rows with segment widths ``(..., segments, w)``."""
    counts = np.minimum(SEGMENT, rows - SEGMENT * np.arange(widths.shape[-2]))
    return np.einsum("...sw,s->...", widths.astype(np.int64), counts)


# ----------------------------------------------------------------------- bit stream

def _pack(widths: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Fields of ``widths`` bits (each value below ``2 ** width``) one after another: uint8."""
    widths = widths.astype(np.uint64)
    total = int(widths.sum())
    start = np.cumsum(widths) - widths
    words = np.zeros(total // 64 + 2, dtype=np.uint64)
    word, shift = start >> np.uint64(6), start & np.uint64(63)
    _or_into(words, word, values << shift)
    over = shift + widths > 64  # the field's high bits spill into the next word
    _or_into(words, word[over] + np.uint64(1), values[over] >> (np.uint64(64) - shift[over]))
    return words.astype("<u8").view(np.uint8)[:-(-total // 8)].copy()


def _or_into(words: np.ndarray, index: np.ndarray, bits: np.ndarray) -> None:
    """``words[index] |= bits`` where ``index`` never decreases (fields in stream order)."""
    if not len(index):
        return
    first = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
    words[index[first].astype(np.intp)] |= np.bitwise_or.reduceat(bits, first)


def _read(words: np.ndarray, start: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Fields of ``widths`` bits at bit positions ``start`` (arrays of one shape) of the stream
    (as uint64 words with a zero word past the end): uint64."""
    start, widths = start.astype(np.uint64), widths.astype(np.uint64)
    word, shift = (start >> np.uint64(6)).astype(np.intp), start & np.uint64(63)
    value = words[word] >> shift
    over = shift + widths > 64
    if over.any():
        high = words[word[over] + 1] << ((np.uint64(64) - shift[over]) & np.uint64(63))
        value[over] |= high
    return value & (np.left_shift(np.uint64(1), widths) - np.uint64(1))


def _words(bits: np.ndarray) -> np.ndarray:
    padded = np.zeros(-(-len(bits) // 8) * 8 + 16, dtype=np.uint8)
    padded[:len(bits)] = bits
    return padded.view("<u8")


# ----------------------------------------------------------------------- writing

def encode_tracks(tracks: list[TrackData], frames: int) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    """The (``tracks`` records, ``widths``, ``bits``) arrays of a clip of ``frames`` samples.
    Coded tracks of one key count, width and order are encoded together."""
    records = np.zeros(len(tracks), TRACK_RECORD)
    key_fields, heads, residual, widths = [], [None] * len(tracks), {}, {}
    groups: dict[tuple[int, int, int], list[int]] = {}
    for k, t in enumerate(tracks):
        keys = np.asarray(t.frames, dtype=np.int64)
        if np.shape(t.codes) != (len(keys), value_width(t.channel, t.layout)):
            raise ValueError(f"track of node {t.node}: {np.shape(t.codes)} values for "
                             f"{len(keys)} keys of width {value_width(t.channel, t.layout)}")
        mode = (SINGLE if len(keys) == 1 and keys[0] == 0 else
                EVERY if len(keys) == frames else BITSET)
        records[k] = (t.node, t.channel, pack_format(t.layout, t.coding, mode), t.step)
        if mode == BITSET:
            mask = np.zeros(frames, dtype=np.uint64)
            mask[keys] = 1
            key_fields.append((np.ones(frames, np.uint64), mask))
        if t.coding == RAW:
            values = np.ascontiguousarray(t.codes, dtype="<f4").view("<u4").astype(np.uint64)
            heads[k] = (np.full(values.size, 32, np.uint64), values.ravel())
        else:
            groups.setdefault((len(keys), np.shape(t.codes)[1], t.coding), []).append(k)
    for (count, _, order), members in groups.items():
        codes = np.stack([np.asarray(tracks[k].codes, dtype=np.int64) for k in members])
        first = zigzag(codes[:, 0])
        res = residuals(codes, order)
        seg = segment_widths(res)
        first_widths = bit_length(first)
        if first_widths.max(initial=0) > MAX_WIDTH or seg.max(initial=0) > MAX_WIDTH:
            raise ValueError(f"track of node {tracks[members[0]].node}: codes need more than "
                             f"{MAX_WIDTH} bits")
        rows = np.repeat(seg, SEGMENT, axis=1)[:, :count - 1]  # each residual's width
        zz = zigzag(res)
        for j, k in enumerate(members):
            heads[k] = (first_widths[j], first[j])
            residual[k] = (rows[j].ravel(), zz[j].ravel())
            widths[k] = np.concatenate([first_widths[j], seg[j].ravel()])
    fields = key_fields + [heads[k] for k in range(len(tracks))] + [
        residual[k] for k in sorted(residual)]
    if fields:
        field_widths = np.concatenate([w for w, _ in fields]).astype(np.uint64)
        bits = _pack(field_widths, np.concatenate([v for _, v in fields]).astype(np.uint64))
    else:
        bits = np.zeros(0, np.uint8)
    width_array = (np.concatenate([widths[k] for k in sorted(widths)]).astype(np.uint8)
                   if widths else np.zeros(0, np.uint8))
    return records, width_array, bits


# ----------------------------------------------------------------------- reading

@dataclass
class StorageLayout:
    """Where every stored number of a clip lies: computed from the records, the key sets and
    the widths, and checked against the array lengths (``storage_layout``)."""

    channel: np.ndarray  # per track
    layout: np.ndarray
    coding: np.ndarray
    width: np.ndarray  # stored components per key
    counts: np.ndarray  # keys
    key_offset: np.ndarray  # (K + 1,)
    frames: np.ndarray  # int32 frame of every key
    head_start: np.ndarray  # bit of each track's first codes (delta) or values (raw)
    first_widths: np.ndarray  # (K, 4) widths of each delta track's first codes
    segment_track: np.ndarray  # per residual segment, in stream order: its track
    segment_widths: np.ndarray  # (segments, 4)
    segment_rows: np.ndarray  # residual rows in it (1..SEGMENT)
    segment_start: np.ndarray  # its first bit


def key_count(clip: Clip) -> int:
    """The keys ``clip`` decodes to, from its records and key sets only (nothing allocated per
    key; 0 for a clip whose frames are out of range, which ``storage_layout`` refuses)."""
    records = np.asarray(clip.tracks)
    frames = int(clip.frames)
    if not 1 <= frames <= MAX_FRAMES:
        return 0
    _, _, mode = unpack_format(records["format"])
    key_bits = int(np.count_nonzero(mode == BITSET)) * frames
    stored = np.asarray(clip.bits)[:-(-key_bits // 8)]
    bitset = int(np.unpackbits(stored, bitorder="little")[:key_bits].sum()) if key_bits else 0
    return int(np.count_nonzero(mode == EVERY)) * frames + int(
        np.count_nonzero(mode == SINGLE)) + bitset


def storage_layout(clip: Clip) -> StorageLayout:
    """Check a clip's track storage for consistency and say where everything lies; raises
    ``StorageError`` naming the field. A few vectorised passes; no value is decoded."""
    records = np.asarray(clip.tracks)
    frames = int(clip.frames)
    if not 1 <= frames <= MAX_FRAMES:
        raise StorageError("frames", f"{frames}, expected 1..{MAX_FRAMES}")
    channel = records["channel"].astype(np.intp)
    layout, coding, mode = unpack_format(records["format"])
    if len(records) and (channel.max() > 2 or (records["format"] >> 7).any() or mode.max() > 2
                         or (layout[channel != ROTATION] != 0).any()
                         or layout[channel == ROTATION].max(initial=0) > FOUR):
        raise StorageError("tracks", "expected channels 0..2, key modes 0..2 and rotation "
                           "layouts 0..4 (0 for translations and scales) in the format byte")
    if ((channel == ROTATION) & (coding == RAW) & (layout != FOUR)).any():
        raise StorageError("tracks", "a float32 rotation track must keep all four components "
                           f"(layout {FOUR})")
    width = np.where((channel == ROTATION) & (layout == FOUR), 4, 3)
    keyed = mode == BITSET
    bits = np.asarray(clip.bits)
    key_bits = int(np.count_nonzero(keyed)) * frames
    if key_bits > 8 * len(bits):
        raise StorageError("bits", f"{len(bits)} bytes cannot hold the key sets "
                           f"({key_bits} bits)")
    sets = np.unpackbits(bits[:-(-key_bits // 8)], bitorder="little")[:key_bits]
    sets = sets.reshape(-1, frames).astype(bool)
    counts = np.where(mode == EVERY, frames, 1)
    counts[keyed] = np.count_nonzero(sets, axis=1)
    if (counts < 1).any():
        raise StorageError("bits", f"track {int(np.flatnonzero(counts < 1)[0])} has no keys")
    key_offset = np.zeros(len(records) + 1, dtype=np.int64)
    np.cumsum(counts, out=key_offset[1:])
    key_frames = (np.arange(key_offset[-1]) - np.repeat(key_offset[:-1], counts)).astype(np.int32)
    key_frames[np.repeat(keyed, counts)] = np.nonzero(sets)[1]
    key_frames[np.repeat(mode == SINGLE, counts)] = 0
    delta = coding != RAW
    segments = np.where(delta, -(-(counts - 1) // SEGMENT), 0)
    entries = np.where(delta, width * (1 + segments), 0)
    widths = np.asarray(clip.widths)
    if int(entries.sum()) != len(widths):
        raise StorageError("widths", f"{len(widths)} entries, the tracks need "
                           f"{int(entries.sum())}")
    if len(widths) and int(widths.max()) > MAX_WIDTH:
        raise StorageError("widths", f"a width of {int(widths.max())} bits, expected at most "
                           f"{MAX_WIDTH}")
    # the widths as rows of 4 (a 3-wide track's 4th width 0): per delta track its first codes'
    # row, then one row per segment
    rows = np.repeat(width, np.where(delta, 1 + segments, 0))
    padded = np.zeros((len(rows), 4), np.int64)
    padded[np.arange(4) < rows[:, None]] = widths
    first_row = np.cumsum(np.where(delta, 1 + segments, 0)) - np.where(delta, 1 + segments, 0)
    first_widths = np.zeros((len(records), 4), np.int64)
    first_widths[delta] = padded[first_row[delta]]
    is_first = np.zeros(len(rows), bool)
    is_first[first_row[delta]] = True
    segment_widths = padded[~is_first]
    segment_track = np.repeat(np.arange(len(records)), segments)
    index = np.arange(len(segment_track)) - np.repeat(np.cumsum(segments) - segments, segments)
    segment_rows = np.minimum(SEGMENT, counts[segment_track] - 1 - SEGMENT * index)
    segment_bits = segment_rows * segment_widths.sum(axis=1)
    head_bits = np.where(delta, first_widths.sum(axis=1), counts * width * 32)
    head_start = key_bits + np.cumsum(head_bits) - head_bits
    residual_start = key_bits + int(head_bits.sum())
    segment_start = residual_start + np.cumsum(segment_bits) - segment_bits
    total = residual_start + int(segment_bits.sum())
    if -(-total // 8) != len(bits):
        raise StorageError("bits", f"{len(bits)} bytes, the tracks need {-(-total // 8)} "
                           f"({total} bits)")
    return StorageLayout(channel, layout, coding, width, counts, key_offset, key_frames,
                         head_start, first_widths, segment_track, segment_widths, segment_rows,
                         segment_start)


def decode_clip(clip: Clip) -> ClipKeys:
    """Every track of ``clip`` decoded at once (after ``storage_layout``'s checks); raises
    ``StorageError`` naming the clip for values no track may hold (non-finite floats, a zero
    rotation)."""
    try:
        return _decode(clip)
    except StorageError as error:
        raise StorageError(error.field, f"clip {clip.name!r}: {error}") from None


def _decode(clip: Clip) -> ClipKeys:
    lay = storage_layout(clip)
    records = np.asarray(clip.tracks)
    words = _words(np.asarray(clip.bits))
    track_of_key = np.repeat(np.arange(len(records)), lay.counts)
    values = np.zeros((len(track_of_key), 4), np.float32)
    raw = lay.coding == RAW
    if raw.any():  # key after key, 32 bits per component
        keys = raw[track_of_key]
        track = track_of_key[keys]
        row = np.flatnonzero(keys) - lay.key_offset[track]
        column = np.arange(4)
        start = lay.head_start[track, None] + (row[:, None] * lay.width[track, None] + column) * 32
        present = column < lay.width[track, None]
        values[keys] = np.where(present, _read(words, start, np.where(present, 32, 0)), 0
                                ).astype(np.uint32).view(np.float32)
    if not raw.all():
        codes = _delta_codes(lay, words, np.flatnonzero(~raw))
        keys = ~raw[track_of_key]
        track = track_of_key[keys]
        steps = records["step"][track]
        decoded = np.empty((len(track), 4), np.float32)
        kind = np.where(lay.channel == ROTATION, lay.layout, -1)[track]  # one call per kind
        for k in sorted(set(kind[np.r_[0, np.flatnonzero(np.diff(kind)) + 1]].tolist())):
            rows = kind == k
            decoded[rows] = dequantise(codes[rows], ROTATION if k >= 0 else 0, max(k, 0),
                                       steps[rows])
        values[keys] = decoded
    _check_values(values, lay.channel[track_of_key], track_of_key)
    return ClipKeys(records["node"].astype(np.intp), lay.channel, lay.key_offset, lay.frames,
                    values)


def _delta_codes(lay: StorageLayout, words: np.ndarray, tracks: np.ndarray) -> np.ndarray:
    """Codes ``(keys, 4)`` of every key of the coded ``tracks`` (in order)."""
    counts = lay.counts[tracks]
    starts = np.cumsum(counts) - counts
    # the residuals, segment after segment (in track order): row j of segment s, component c
    widths = lay.segment_widths
    rows = np.arange(SEGMENT)
    start = (lay.segment_start[:, None, None]
             + rows[None, :, None] * widths.sum(axis=1)[:, None, None]
             + (np.cumsum(widths, axis=1) - widths)[:, None, :])
    valid = rows[None, :] < lay.segment_rows[:, None]
    residual = unzigzag(_read(words, start[valid],
                              np.broadcast_to(widths[:, None, :], start.shape)[valid]))
    diffs = np.zeros((int(counts.sum()), 4), np.int64)  # each track: a 0 row, then residuals
    later = np.ones(len(diffs), bool)
    later[starts] = False
    diffs[later] = residual.reshape(-1, 4)
    order = np.repeat(lay.coding[tracks], counts)
    for step in range(int(order.max(initial=0))):  # integrate: a running sum per track
        summed = np.cumsum(diffs, axis=0)
        summed -= np.repeat(summed[starts], counts, axis=0)
        np.copyto(diffs, summed, where=(order > step)[:, None])
    first = lay.first_widths[tracks]
    head = lay.head_start[tracks, None] + np.cumsum(first, axis=1) - first
    return np.repeat(unzigzag(_read(words, head, first)), counts, axis=0) + diffs


def _check_values(values: np.ndarray, channel: np.ndarray, track_of_key: np.ndarray) -> None:
    bad = ~np.isfinite(values).all(axis=1)
    bad |= (channel == ROTATION) & (np.einsum("ij,ij->i", values, values) == 0)
    if bad.any():
        key = int(np.flatnonzero(bad)[0])
        raise StorageError("bits", f"track {int(track_of_key[key])}: a key value is not finite "
                           "or a rotation is zero")
