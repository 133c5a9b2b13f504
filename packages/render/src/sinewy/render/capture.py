"""Frame capture: a frame to a numpy array or a PNG, many frames to an animated GIF."""

from __future__ import annotations

import io
import os
import struct
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import BinaryIO

import numpy as np
from PIL import Image
from sinewy.core.fileio import atomic_path


def _check_frame(frame: np.ndarray, where: str) -> np.ndarray:
    array = np.asarray(frame)
    if array.ndim != 3 or array.shape[2] not in (3, 4) or array.dtype != np.uint8:
        raise ValueError(
            f"{where}: frame has shape {array.shape} and dtype {array.dtype}, "
            "expected (H, W, 3 or 4) uint8"
        )
    return array


def save_png(frame: np.ndarray, path: str | Path) -> None:
    """Write one frame (H, W, 3|4 uint8, top row first) as a PNG, atomically."""
    target = Path(path)
    image = Image.fromarray(_check_frame(frame, str(target)))
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as temporary:
        image.save(temporary, format="PNG")


def save_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 30.0) -> None:
    """Write frames as a looping animated GIF at ``fps`` (at most 50), atomically. Pillow
    merges a frame identical to the previous one into a longer frame."""
    target = Path(path)
    if not frames:
        raise ValueError(f"{target}: no frames to write")
    if fps <= 0:
        raise ValueError(f"{target}: fps must be > 0, got {fps}")
    images = [Image.fromarray(_check_frame(f, f"{target} frame {i}")[..., :3])
              for i, f in enumerate(frames)]
    for index, image in enumerate(images):
        if image.size != images[0].size:
            raise ValueError(
                f"{target} frame {index}: {image.width}x{image.height} pixels, expected "
                f"{images[0].width}x{images[0].height} like frame 0"
            )
    # GIF delays are whole centiseconds and viewers slow delays under 2 cs down to 10 cs, so a
    # frame lasts at least 20 ms (60 fps plays at 50 fps)
    duration = max(20, 10 * round(100 / fps))

    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as temporary:
        images[0].save(temporary, format="GIF", save_all=True, append_images=images[1:],
                       duration=duration, loop=0, optimize=False)


def load_png(path: str | Path) -> np.ndarray:
    """An image file as (H, W, 3) uint8."""
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).copy()


def _check_target(path: Path) -> None:
    """Refuse a recording target that cannot be written, before the frames are rendered."""
    if path.suffix.lower() not in (".gif", ".png"):
        raise ValueError(f"--record {path}: expected a .gif or .png file name")
    if path.is_dir():
        raise ValueError(f"--record {path}: cannot write there: it is a folder")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent  # save() makes the missing folders
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"--record {path}: cannot write there: {folder} is not a writable folder")


class Recorder:
    """Resource: takes every ``every``-th rendered frame. With a ``.gif`` path each is encoded
    into the file as it comes (``GifStream``: memory stays one frame, however long the run);
    with a ``.png`` path the last frame is kept; with no path the frames are kept in ``frames``
    (tests read them). ``save()`` finishes the file; the render plugin calls it at shutdown."""

    def __init__(
        self, path: str | Path | None = None, *, every: int = 1, fps: float = 30.0
    ) -> None:
        if path is not None:
            _check_target(Path(path))
        if every < 1:
            raise ValueError(f"Recorder: every must be >= 1, got {every}")
        self.path = None if path is None else Path(path)
        self.every = every
        self.fps = fps
        self.frames: list[np.ndarray] = []
        self._gif: GifStream | None = None
        self._seen = 0

    def offer(self, frame_reader: Callable[[], np.ndarray]) -> None:
        """Called once per rendered frame with a function reading that frame."""
        if self._seen % self.every == 0:
            frame = frame_reader()
            if self.path is not None and self.path.suffix.lower() == ".gif":
                if self._gif is None:
                    self._gif = GifStream(self.path, self.fps / self.every)
                self._gif.add(frame)
            else:
                if self.path is not None:  # .png: only the last frame is written
                    self.frames.clear()
                self.frames.append(frame)
        self._seen += 1

    def save(self) -> None:
        """Finish ``path`` (nothing when no path or no frame)."""
        if self._gif is not None:
            self._gif.close()
        elif self.path is not None and self.frames:
            save_png(self.frames[-1], self.path)


_GIF_TRAILER = b"\x3b"


class GifStream:
    """A looping animated GIF written frame by frame (atomically: the file appears at
    ``close()``). Each frame is encoded by Pillow alone, with its own colour table, and its
    blocks are appended to the file, so memory holds one frame. A frame identical to the one
    before lengthens it; a frame of another size is centred on (or cropped to) the first's."""

    def __init__(self, path: str | Path, fps: float = 30.0) -> None:
        self.path = Path(path)
        if fps <= 0:
            raise ValueError(f"{self.path}: fps must be > 0, got {fps}")
        # GIF delays are whole centiseconds and viewers slow delays under 2 cs down to 10 cs,
        # so a frame lasts at least 20 ms (60 fps plays at 50 fps)
        self.delay = max(2, round(100 / fps))
        self.frames = 0
        self._stack = ExitStack()
        self._file: BinaryIO | None = None
        self._size: tuple[int, int] | None = None
        self._pending: tuple[bytes, int] | None = None  # encoded frame blocks, its delay

    def add(self, frame: np.ndarray) -> None:
        """Encode one (H, W, 3|4) uint8 frame."""
        image = _check_frame(frame, f"{self.path} frame {self.frames}")[..., :3]
        if self._size is None:
            self._open(image.shape[1], image.shape[0])
        image = _fit(image, self._size)
        blocks = _frame_blocks(image)
        self.frames += 1
        if self._pending is not None and self._pending[0] == blocks:
            self._pending = (blocks, self._pending[1] + self.delay)
            return
        self._flush()
        self._pending = (blocks, self.delay)

    def close(self) -> None:
        """Write the last frame and the trailer, and put the file in place."""
        if self._file is None:
            raise ValueError(f"{self.path}: no frames to write")
        self._flush()
        self._file.write(_GIF_TRAILER)
        self._file.close()
        self._stack.close()
        self._file = None

    def _open(self, width: int, height: int) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        temporary = self._stack.enter_context(atomic_path(self.path))
        self._file = open(temporary, "wb")  # noqa: SIM115 (closed in close())
        self._size = (width, height)
        screen = struct.pack("<6sHHBBB", b"GIF89a", width, height, 0x70, 0, 0)
        loop = b"\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00"
        self._file.write(screen + loop)

    def _flush(self) -> None:
        if self._pending is None:
            return
        blocks, delay = self._pending
        while delay > 0:  # a delay is 16 bits of centiseconds
            part = min(delay, 0xFFFF)
            control = struct.pack("<BBBBHBB", 0x21, 0xF9, 4, 0x04, part, 0, 0)  # keep the frame
            self._file.write(control + blocks)
            delay -= part
        self._pending = None


def _fit(image: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    width, height = size
    if image.shape[:2] == (height, width):
        return image
    canvas = np.zeros((height, width, 3), np.uint8)
    h, w = min(height, image.shape[0]), min(width, image.shape[1])
    top, left = (height - h) // 2, (width - w) // 2
    y, x = (image.shape[0] - h) // 2, (image.shape[1] - w) // 2
    canvas[top:top + h, left:left + w] = image[y:y + h, x:x + w]
    return canvas


def _frame_blocks(image: np.ndarray) -> bytes:
    """One frame as GIF blocks: its image descriptor with a local colour table, then its LZW
    data, from the single-frame GIF that Pillow writes of it."""
    encoded = io.BytesIO()
    Image.fromarray(image).save(encoded, format="GIF", optimize=False)
    data = encoded.getvalue()
    packed = data[10]
    table = data[13:13 + 3 * (2 << (packed & 7))] if packed & 0x80 else b""
    at = 13 + len(table)
    while data[at] == 0x21:  # extensions: label, then sub-blocks to a zero length
        at += 2
        while data[at]:
            at += data[at] + 1
        at += 1
    assert data[at] == 0x2C, "Pillow wrote no image descriptor"
    descriptor = bytearray(data[at:at + 10])
    at += 10
    if descriptor[9] & 0x80:  # Pillow gave the frame a local table already
        size = 3 * (2 << (descriptor[9] & 7))
        table, at = data[at:at + size], at + size
    else:
        descriptor[9] = (descriptor[9] & 0x40) | 0x80 | (packed & 7)
    return bytes(descriptor) + table + data[at:-1]  # up to the trailer

