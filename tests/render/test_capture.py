"""Capture: PNG and GIF writing (atomic), the recorder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from sinewy.render.capture import GifStream, Recorder, load_png, save_gif, save_png


def _frames(count: int) -> list[np.ndarray]:
    frames = []
    for i in range(count):
        frame = np.zeros((8, 10, 3), np.uint8)
        frame[:, i] = (255, 255, 255)
        frames.append(frame)
    return frames


def test_png_round_trip(tmp_path: Path) -> None:
    frame = np.random.default_rng(1).integers(0, 256, (5, 7, 3), dtype=np.uint8)
    save_png(frame, tmp_path / "sub" / "f.png")
    assert np.array_equal(load_png(tmp_path / "sub" / "f.png"), frame)
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["f.png"]  # no temp file left


def test_gif_has_every_frame(tmp_path: Path) -> None:
    save_gif(_frames(4), tmp_path / "a.gif", fps=20)
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == 4
        assert gif.info["duration"] == 50
        gif.seek(2)
        assert np.asarray(gif.convert("RGB"))[0, 2].tolist() == [255, 255, 255]


def test_failed_write_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="expected"):
        save_png(np.zeros((4, 4), np.float32), tmp_path / "x.png")
    with pytest.raises(ValueError, match="no frames"):
        save_gif([], tmp_path / "x.gif")
    assert list(tmp_path.iterdir()) == []


def test_recorder_keeps_every_nth_and_saves(tmp_path: Path) -> None:
    frames = iter(_frames(6))
    recorder = Recorder(tmp_path / "r.gif", every=2)
    for _ in range(6):
        recorder.offer(lambda: next(frames))
    assert recorder.frames == []  # encoded into the file as they come, not kept
    recorder.save()
    with Image.open(tmp_path / "r.gif") as gif:
        assert gif.n_frames == 3
    with pytest.raises(ValueError, match=r"\.gif or \.png"):
        Recorder(tmp_path / "r.mp4")


def test_png_recorder_keeps_only_the_last_frame(tmp_path: Path) -> None:
    frames = iter(_frames(3))
    recorder = Recorder(tmp_path / "last.png")
    for _ in range(3):
        recorder.offer(lambda: next(frames))
    assert len(recorder.frames) == 1
    recorder.save()
    assert load_png(tmp_path / "last.png")[0].tolist() == _frames(3)[2][0].tolist()


def test_frames_of_different_sizes(tmp_path: Path) -> None:
    # a frame resized mid-recording (a window the user resized, Renderer.context.resize)
    wide = np.full((4, 16, 3), 200, np.uint8)
    with pytest.raises(ValueError, match=r"b\.gif frame 1: 16x4 pixels, expected 10x8"):
        save_gif([_frames(1)[0], wide], tmp_path / "b.gif")
    assert list(tmp_path.iterdir()) == []
    frames = iter([_frames(1)[0], wide])
    recorder = Recorder(tmp_path / "r.gif")
    for _ in range(2):
        recorder.offer(lambda: next(frames))
    recorder.save()  # a streamed GIF keeps the first frame's size: later ones centred/cropped
    with Image.open(tmp_path / "r.gif") as gif:
        assert gif.size == (10, 8) and gif.n_frames == 2
        first = np.asarray(gif.convert("RGB"))
        gif.seek(1)
        second = np.asarray(gif.convert("RGB"))
    assert first[0, 0].tolist() == [255, 255, 255] and first[:, 1:].max() == 0
    assert second[2:6].min() == 200 and second[:2].max() == 0 and second[6:].max() == 0


def test_streamed_gif_is_the_frames_exactly(tmp_path: Path) -> None:
    """Frames of at most 256 colours come back from Pillow's decoder pixel for pixel, each with
    its own colours; identical frames in a row become one longer frame."""
    rng = np.random.default_rng(5)
    palettes = [rng.integers(0, 256, (200, 3), dtype=np.uint8) for _ in range(5)]
    frames = [p[rng.integers(0, 200, (24, 31))] for p in palettes]
    sequence = [frames[0], frames[1], frames[1], frames[1], frames[2], frames[3], frames[4]]
    stream = GifStream(tmp_path / "s.gif", fps=25)
    for frame in sequence:
        stream.add(frame)
    assert not (tmp_path / "s.gif").exists()  # appears whole at close
    stream.close()
    with Image.open(tmp_path / "s.gif") as gif:
        assert gif.n_frames == 5 and gif.info.get("loop") == 0
        decoded, durations = [], []
        for index in range(gif.n_frames):
            gif.seek(index)
            decoded.append(np.asarray(gif.convert("RGB")))
            durations.append(gif.info["duration"])
    for got, want in zip(decoded, frames, strict=True):
        assert np.array_equal(got, want)
    assert durations == [40, 120, 40, 40, 40]
    assert [p.name for p in tmp_path.iterdir()] == ["s.gif"]


def test_a_long_recording_stays_in_bounded_memory(tmp_path: Path) -> None:
    """600 frames of 320x240 (2 minutes of a 640x480 window kept as frames would be gigabytes):
    the recorder keeps none, and the file grows while it records."""
    rng = np.random.default_rng(2)
    base = rng.integers(0, 256, (64, 3), dtype=np.uint8)[rng.integers(0, 64, (240, 320))]
    recorder = Recorder(tmp_path / "long.gif", fps=20)
    sizes = []
    for i in range(600):
        frame = np.roll(base, i, axis=1)
        recorder.offer(lambda frame=frame: frame)
        if i % 200 == 199:
            temporary = next(tmp_path.glob(".long.gif.*.tmp"))
            sizes.append(temporary.stat().st_size)
            assert recorder.frames == []
    recorder.save()
    assert sizes[0] < sizes[1] < sizes[2]
    with Image.open(tmp_path / "long.gif") as gif:
        assert gif.n_frames == 600
