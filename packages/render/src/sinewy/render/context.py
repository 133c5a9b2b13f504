"""The GL context: a glfw window when a display is there, else headless EGL into an offscreen
framebuffer. Game code sees the same ``RenderContext`` either way."""

from __future__ import annotations

import ctypes
import functools
import os
import sys
import weakref
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import glfw
import moderngl
import numpy as np
from sinewy.core.errors import SinewyError

GL_REQUIRE = 430


class RenderContextError(SinewyError, RuntimeError):
    """The GL context or window could not be created."""


def display_available() -> bool:
    """True when a window can be opened: an X11/Wayland display on Linux, always elsewhere."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


#: The RenderContext of each moderngl context (by id), for ``made_current``.
_CONTEXTS: weakref.WeakValueDictionary[int, RenderContext] = weakref.WeakValueDictionary()


@contextmanager
def made_current(ctx: moderngl.Context) -> Iterator[None]:
    """Make ``ctx`` current for the block, through its RenderContext's ``use()`` (a window's
    or headless App's); a context without one is taken as made current by its caller. For GL
    work outside a frame: a hot reload's recompiles and uploads."""
    context = _CONTEXTS.get(id(ctx))
    if context is None or context.ctx is not ctx:
        yield
        return
    with context.use():
        yield


class RenderContext:
    """A moderngl context and the framebuffer frames are drawn into.

    Use ``RenderContext.create(...)``; ``window`` is the glfw window, or None headless.
    """

    def __init__(
        self, ctx: moderngl.Context, window: Any | None, size: tuple[int, int],
        samples: int = 0,
    ) -> None:
        self.ctx = ctx
        self.window = window
        self.samples = samples  # MSAA samples per pixel (0: none)
        self._offscreen: moderngl.Framebuffer | None = None
        self._resolved: moderngl.Framebuffer | None = None  # MSAA frames resolved for read()
        self._egl_handle: int | None = None
        self._window_depth = 0  # nesting of use() blocks on a window's context
        self._gl_flush: Any = None  # glFlush of this context, resolved on first use
        self.size = size
        _CONTEXTS[id(ctx)] = self
        if window is None:
            self._make_offscreen(size)

    @classmethod
    def create(
        cls,
        width: int = 640,
        height: int = 480,
        *,
        headless: bool | None = None,
        title: str = "sinewy",
        visible: bool = True,
        vsync: bool = True,
        samples: int = 0,
    ) -> RenderContext:
        """A window when ``headless`` is False (or None and a display is there), else EGL;
        ``samples`` per pixel of multisample anti-aliasing (0, 2, 4 or 8)."""
        if width <= 0 or height <= 0:
            raise RenderContextError(f"size {width}x{height}: expected positive width and height")
        if samples not in (0, 2, 4, 8):
            raise RenderContextError(f"msaa {samples!r}: expected 0, 2, 4 or 8 samples")
        if headless is None:
            headless = not display_available()
        if headless:
            return cls.headless(width, height, samples)
        return cls.windowed(width, height, title=title, visible=visible, vsync=vsync,
                            samples=samples)

    @classmethod
    def headless(cls, width: int, height: int, samples: int = 0) -> RenderContext:
        """A standalone EGL context rendering into an offscreen RGBA8 + depth framebuffer
        (multisampled with ``samples``)."""
        try:
            ctx = moderngl.create_standalone_context(backend="egl", require=GL_REQUIRE)
        except Exception as exc:
            raise RenderContextError(
                f"cannot create a headless EGL OpenGL 4.3 context: {exc}"
            ) from exc
        try:
            if samples > ctx.max_samples:
                raise RenderContextError(f"msaa {samples}: this GL driver has at most "
                                         f"{ctx.max_samples} samples")
            context = cls(ctx, None, (width, height), samples)
        except BaseException:
            ctx.release()
            raise
        context._egl_handle = _egl_current_context()  # creating it made it current
        return context

    @classmethod
    def windowed(
        cls,
        width: int,
        height: int,
        *,
        title: str = "sinewy",
        visible: bool = True,
        vsync: bool = True,
        samples: int = 0,
    ) -> RenderContext:
        """A glfw window with an OpenGL 4.3 core context (``vsync``: swap on the display's
        refresh; ``samples`` of MSAA)."""
        _release_egl_current()
        if not glfw.init():
            raise RenderContextError(f"cannot initialise glfw: {_glfw_error()}")
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.VISIBLE, visible)
        glfw.window_hint(glfw.DEPTH_BITS, 24)
        glfw.window_hint(glfw.SAMPLES, samples)
        window = glfw.create_window(width, height, title, None, None)
        if not window:
            message = _glfw_error()
            glfw.terminate()
            raise RenderContextError(f"cannot open a {width}x{height} glfw window: {message}")
        glfw.make_context_current(window)
        glfw.swap_interval(1 if vsync else 0)
        try:
            ctx = moderngl.create_context(require=GL_REQUIRE)
        except Exception as exc:
            glfw.destroy_window(window)
            glfw.terminate()
            raise RenderContextError(f"the window's OpenGL context is unusable: {exc}") from exc
        finally:
            glfw.make_context_current(None)
        return cls(ctx, window, tuple(glfw.get_framebuffer_size(window)), samples)

    @contextmanager
    def use(self) -> Iterator[RenderContext]:
        """Make this context current for the block (blocks nest): every GL call on this context
        goes inside, so several contexts (and EGL beside a glfw window's GLX context) live in one
        process.

        A headless context stays current afterwards (releasing it would flush every frame); a
        window's context is released, as GLX refuses to become current while EGL is.
        """
        if self.window is None:
            if self._egl_handle is None or _egl_current_context() != self._egl_handle:
                self.ctx.__enter__()
            yield self
            return
        if self._window_depth == 0:
            _release_egl_current()  # glvnd refuses a GLX make-current while EGL has one
            glfw.make_context_current(self.window)
        self._window_depth += 1
        try:
            yield self
        finally:
            self._window_depth -= 1
            if self._window_depth == 0:
                glfw.make_context_current(None)

    def flush(self) -> None:
        """Hand the GL commands queued so far to the driver without waiting (glFlush; moderngl
        has no call for it): a software rasteriser such as llvmpipe starts drawing them on its
        own threads while this thread queues the next ones. Inside ``use()``."""
        if self._gl_flush is None:
            if self.window is None:
                egl = _egl()
                assert egl is not None  # the headless context was made through it
                address = egl.eglGetProcAddress(b"glFlush")
            else:
                address = glfw.get_proc_address("glFlush")
            if not address:
                raise RenderContextError("the GL driver gives no glFlush")
            self._gl_flush = ctypes.CFUNCTYPE(None)(address)
        self._gl_flush()

    @property
    def framebuffer(self) -> moderngl.Framebuffer:
        """The framebuffer a frame is drawn into: the window's screen or the offscreen one."""
        return self.ctx.screen if self._offscreen is None else self._offscreen

    def _make_offscreen(self, size: tuple[int, int]) -> None:
        with self.use():
            largest = min(self.ctx.info["GL_MAX_RENDERBUFFER_SIZE"],
                          *self.ctx.info["GL_MAX_VIEWPORT_DIMS"])
            if max(size) > largest:
                raise RenderContextError(
                    f"size {size[0]}x{size[1]}: this GL driver draws frames of at most "
                    f"{largest}x{largest} pixels"
                )
            self._free_offscreen()
            self._offscreen = self.ctx.framebuffer(
                color_attachments=[self.ctx.renderbuffer(size, 4, samples=self.samples)],
                depth_attachment=self.ctx.depth_renderbuffer(size, samples=self.samples),
            )
        self.size = size

    def resize(self, width: int, height: int) -> None:
        """Change the frame size: the offscreen framebuffer, or the window."""
        if width <= 0 or height <= 0:
            raise RenderContextError(f"size {width}x{height}: expected positive width and height")
        if self.window is None:
            self._make_offscreen((width, height))
        else:
            glfw.set_window_size(self.window, width, height)
            self.size = tuple(glfw.get_framebuffer_size(self.window))

    def begin_frame(self) -> tuple[int, int]:
        """Bind the target framebuffer for a new frame; returns its (width, height)."""
        if self.window is not None:
            self.size = tuple(glfw.get_framebuffer_size(self.window))
        target = self.framebuffer
        target.use()
        return self.size

    def end_frame(self) -> bool:
        """Present the frame (swap and poll events in a window); False once the window is closed."""
        if self.window is None:
            return True
        glfw.swap_buffers(self.window)
        glfw.poll_events()
        return not glfw.window_should_close(self.window)

    def read(self) -> np.ndarray:
        """The current frame as an (height, width, 3) uint8 array, top row first."""
        width, height = self.size
        with self.use():
            self.ctx.finish()
            source = self.framebuffer
            if self.samples:  # a multisampled frame is resolved before it is read
                if self._resolved is None or self._resolved.size != (width, height):
                    self._free_resolved()
                    self._resolved = self.ctx.framebuffer(
                        color_attachments=[self.ctx.renderbuffer((width, height), 4)])
                self.ctx.copy_framebuffer(self._resolved, source)
                source = self._resolved
            data = source.read(viewport=(0, 0, width, height), components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(height, width, 3)[::-1].copy()

    def release(self) -> None:
        """Free the GL objects, the context and the window."""
        with self.use():
            self._free_offscreen()
            self._free_resolved()
        self.ctx.release()
        if self.window is None:
            _release_egl_current()
        if self.window is not None:
            glfw.destroy_window(self.window)
            glfw.terminate()
            self.window = None

    def _free_resolved(self) -> None:
        if self._resolved is not None:
            self._resolved.color_attachments[0].release()
            self._resolved.release()
            self._resolved = None

    def _free_offscreen(self) -> None:
        if self._offscreen is None:
            return
        for attachment in (*self._offscreen.color_attachments, self._offscreen.depth_attachment):
            attachment.release()
        self._offscreen.release()
        self._offscreen = None


def _glfw_error() -> str:
    code, description = glfw.get_error()
    if not code:
        return "no error reported (no display? DISPLAY is " + repr(os.environ.get("DISPLAY")) + ")"
    text = description.decode() if isinstance(description, bytes) else description
    return f"{text} (glfw error {code:#x})"


@functools.cache
def _egl() -> ctypes.CDLL | None:
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return None
    egl.eglGetCurrentDisplay.restype = ctypes.c_void_p
    egl.eglGetCurrentContext.restype = ctypes.c_void_p
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    return egl


def _egl_current_context() -> int | None:
    """The EGL context current on this thread (an opaque handle), or None."""
    egl = _egl()
    return None if egl is None else egl.eglGetCurrentContext()


def _release_egl_current() -> None:
    """Leave no EGL context current on this thread (so that a GLX one can be made current)."""
    egl = _egl()
    display = None if egl is None else egl.eglGetCurrentDisplay()
    if display:
        egl.eglMakeCurrent(display, None, None, None)
