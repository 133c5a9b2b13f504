"""Frame capture: a frame to a numpy array or a PNG, many frames to an animated GIF."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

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
    """Resource: keeps every ``every``-th rendered frame; ``save()`` writes them to ``path``
    (``.gif`` animated, ``.png`` the last frame, the only one kept). The render plugin saves it
    at shutdown. Frames are kept uncompressed: 0.9 MB per 640x480 frame."""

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
        self._seen = 0

    def offer(self, frame_reader: Callable[[], np.ndarray]) -> None:
        """Called once per rendered frame with a function reading that frame."""
        if self._seen % self.every == 0:
            if self.path is not None and self.path.suffix.lower() == ".png":
                self.frames.clear()
            self.frames.append(frame_reader())
        self._seen += 1

    def save(self) -> None:
        """Write the recorded frames to ``path`` (nothing when no path or no frame)."""
        if self.path is None or not self.frames:
            return
        if self.path.suffix.lower() == ".png":
            save_png(self.frames[-1], self.path)
        else:
            save_gif(_on_one_canvas(self.frames), self.path, self.fps / self.every)


def _on_one_canvas(frames: list[np.ndarray]) -> list[np.ndarray]:
    """The frames as they are when all have one size; else each centred on a black canvas of
    the largest height and width (the frame was resized during the recording)."""
    height = max(f.shape[0] for f in frames)
    width = max(f.shape[1] for f in frames)
    if all(f.shape[:2] == (height, width) for f in frames):
        return frames
    placed = []
    for frame in frames:
        canvas = np.zeros((height, width, frame.shape[2]), np.uint8)
        top, left = (height - frame.shape[0]) // 2, (width - frame.shape[1]) // 2
        canvas[top:top + frame.shape[0], left:left + frame.shape[1]] = frame
        placed.append(canvas)
    return placed
