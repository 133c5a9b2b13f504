"""Fixtures of the input tests: a private Xvfb server and a glfw window on it."""

from __future__ import annotations

import os
import select
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from typing import IO, Any

import pytest


@pytest.fixture(scope="session")
def xvfb_display() -> Iterator[str]:
    """The DISPLAY of an Xvfb server started for these tests; skips when Xvfb cannot start."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (scripts/ensure-system-deps installs it as root)")
    with tempfile.TemporaryFile() as log:  # not a pipe: a chatty server must never block
        yield from _run_xvfb(log)


def _run_xvfb(log: IO[bytes]) -> Iterator[str]:
    read_fd, write_fd = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", "640x480x24", "-nolisten", "tcp",
         "-noreset"],  # no server reset when the last client goes: the next test connects
        pass_fds=(write_fd,),
        stdout=subprocess.DEVNULL,
        stderr=log,
    )
    os.close(write_fd)
    number = b""
    while not number.endswith(b"\n"):
        ready, _, _ = select.select([read_fd], [], [], 10.0)
        chunk = os.read(read_fd, 16) if ready else b""
        if not chunk:
            break
        number += chunk
    os.close(read_fd)
    if not number.strip().isdigit():
        server.kill()
        server.wait(timeout=10)
        log.seek(0)
        pytest.skip(f"Xvfb did not start: {log.read().decode(errors='replace').strip()[-300:]}")
    try:
        yield f":{number.decode().strip()}"
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.fixture
def glfw_window(xvfb_display: str, monkeypatch: pytest.MonkeyPatch) -> Iterator[Any]:
    """A shown, focused 320x240 glfw window (no GL context) on the private Xvfb."""
    import glfw

    monkeypatch.setenv("DISPLAY", xvfb_display)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    glfw.init_hint(glfw.PLATFORM, glfw.PLATFORM_X11)
    if not glfw.init():
        pytest.fail(f"glfw.init failed on Xvfb {xvfb_display}")
    try:
        glfw.window_hint(glfw.CLIENT_API, glfw.NO_API)
        handle = glfw.create_window(320, 240, "sinewy input test", None, None)
        assert handle, "glfw.create_window failed"
        glfw.show_window(handle)
        glfw.focus_window(handle)
        glfw.poll_events()
        yield handle
        glfw.destroy_window(handle)
    finally:
        glfw.terminate()
