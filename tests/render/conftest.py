"""Render test fixtures: a headless EGL context, a private Xvfb display, golden-image checks."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))  # render_scenes: the known scenes shared by several test modules


@pytest.fixture(scope="session")
def _egl_context():
    import moderngl

    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=430)
    except Exception as exc:
        pytest.skip(f"no headless EGL OpenGL 4.3 context here: {exc}")
    from sinewy.render.context import _release_egl_current

    _release_egl_current()  # current only inside the tests that use it
    yield ctx
    ctx.release()


@pytest.fixture
def gl(_egl_context):
    """A standalone headless EGL OpenGL 4.3 moderngl context, current during the test (skips
    where EGL is missing)."""
    with _egl_context:
        yield _egl_context


@pytest.fixture(scope="session")
def xvfb() -> Iterator[str]:
    """A private Xvfb server on a free display number; yields its DISPLAY (e.g. ":7").

    Skips, saying why, where Xvfb is not installed or does not start.
    """
    binary = shutil.which("Xvfb")
    if binary is None:
        pytest.skip("Xvfb is not installed (scripts/ensure-system-deps installs it)")
    read_end, write_end = os.pipe()
    process = subprocess.Popen(
        [binary, "-displayfd", str(write_end), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        pass_fds=(write_end,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    os.close(write_end)
    with os.fdopen(read_end) as pipe:
        number = pipe.readline().strip()  # Xvfb writes the display it chose once it is ready
    if not number:
        process.kill()
        _, err = process.communicate(timeout=10)
        pytest.skip(f"Xvfb did not start: {err.decode(errors='replace').strip()[-300:]}")
    try:
        yield f":{number}"
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@pytest.fixture
def display(xvfb: str, monkeypatch: pytest.MonkeyPatch) -> str:
    """DISPLAY set to the private Xvfb for this test."""
    monkeypatch.setenv("DISPLAY", xvfb)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    return xvfb


@pytest.fixture
def golden():
    """``golden(frame, name)``: compare with (or regenerate) tests/render/golden/<name>.png."""
    from render_scenes import assert_golden

    return assert_golden
