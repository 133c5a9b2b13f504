"""GLSL programs from files: package data or user paths, with errors that name the file and line."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

import moderngl
from sinewy.core.app import App, resolve_path
from sinewy.core.errors import SinewyError
from sinewy.core.paths import MissingFileError
from sinewy.core.watch import watch_file
from sinewy.render.context import made_current

SHADER_DIR = resources.files("sinewy.render") / "shaders"

# Driver log line numbers: Mesa "0:12(5): error", NVIDIA "0(12) : error", others "ERROR: 0:12: ...".
_LOG_LINE = re.compile(r"^(?:ERROR:\s*|WARNING:\s*)?\d+[:(](\d+)\)?")
_STAGE_TITLES = {"vertex_shader": "vertex", "fragment_shader": "fragment",
                 "compute_shader": "compute"}


class ShaderError(SinewyError, RuntimeError):
    """A GLSL program failed to compile or link; the message names the files and lines."""


def _find_source(name: str | Path) -> Path:
    """The file of a shader: a relative name is looked for among the shaders shipped with
    sinewy-render, then in the game's folder (``resolve_path``); an absolute path is itself."""
    try:
        return resolve_path(name, shipped=(SHADER_DIR,), what="shader")
    except MissingFileError as exc:
        raise ShaderError(str(exc)) from None


def _read_source(path: Path) -> tuple[str, str]:
    """(label, text) of the shader file ``path``."""
    shipped = Path(str(SHADER_DIR))
    label = f"sinewy/render/shaders/{path.relative_to(shipped)}" if path.is_relative_to(
        shipped) else str(path)
    try:
        return label, path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else f"not UTF-8 text ({exc.reason})"
        raise ShaderError(f"{path}: cannot read shader source: {reason}") from exc


def _explain(stage_file: dict[str, tuple[str, str]], message: str) -> str:
    """Rewrite a moderngl compile/link message so each log line is prefixed by file:line."""
    out: list[str] = []
    current: tuple[str, str] | None = None
    lines = message.splitlines()
    for i, line in enumerate(lines):
        stage = _STAGE_TITLES.get(line.strip())
        if stage is not None and i + 1 < len(lines) and set(lines[i + 1].strip()) == {"="}:
            current = stage_file.get(stage)
            continue
        if not line.strip() or set(line.strip()) == {"="}:
            continue
        match = _LOG_LINE.match(line.strip())
        if current is not None and match:
            label, text = current
            number = int(match.group(1))
            source_lines = text.splitlines()
            shown = source_lines[number - 1].strip() if 0 < number <= len(source_lines) else ""
            out.append(f"{label}:{number}: {line.strip()}")
            if shown:
                out.append(f"    {number} | {shown}")
        else:
            out.append(line.strip())
    return "\n".join(out)


class Shader:
    """A vertex + fragment GLSL program, compiled lazily for each GL context it is used with.

    ``Shader("mesh.vert", "mesh.frag")`` reads the shaders shipped with sinewy-render; another
    relative name (``"shaders/glow.frag"``) is the game's file, in the game's folder. Made in a
    watching App (``sinewy run --watch``), a game's shader recompiles when its files change.
    """

    def __init__(self, vertex: str | Path, fragment: str | Path) -> None:
        self._paths = (_find_source(vertex), _find_source(fragment))
        self.vertex_label, self.vertex_source = _read_source(self._paths[0])
        self.fragment_label, self.fragment_source = _read_source(self._paths[1])
        self._programs: dict[int, tuple[moderngl.Context, moderngl.Program]] = {}
        shipped = Path(str(SHADER_DIR))
        for path in self._paths:
            if not path.is_relative_to(shipped):
                watch_file(App.current(), path, lambda _path: self.reload(), what="shader")

    def __repr__(self) -> str:
        return f"Shader({self.vertex_label!r}, {self.fragment_label!r})"

    def program(self, ctx: moderngl.Context) -> moderngl.Program:
        """The compiled program for ``ctx``; raises ShaderError naming the file and line."""
        cached = self._programs.get(id(ctx))
        if cached is not None and cached[0] is ctx:
            return cached[1]
        program = self._compile(ctx, self.vertex_source, self.fragment_source)
        self._programs[id(ctx)] = (ctx, program)
        return program

    def reload(self) -> None:
        """Read the files again and recompile in every context compiled for; a ShaderError
        (naming the file and line) keeps the old sources and programs."""
        vertex, fragment = _read_source(self._paths[0])[1], _read_source(self._paths[1])[1]
        compiled = {}
        for key, (ctx, _) in self._programs.items():
            with made_current(ctx):
                compiled[key] = (ctx, self._compile(ctx, vertex, fragment))
        for ctx, old in self._programs.values():
            with made_current(ctx):
                old.release()
        self.vertex_source, self.fragment_source = vertex, fragment
        self._programs = compiled

    def _compile(self, ctx: moderngl.Context, vertex: str, fragment: str) -> moderngl.Program:
        try:
            return ctx.program(vertex_shader=vertex, fragment_shader=fragment)
        except moderngl.Error as exc:
            stages = {"vertex": (self.vertex_label, vertex),
                      "fragment": (self.fragment_label, fragment)}
            what = "link" if "Linker" in str(exc) else "compile"
            raise ShaderError(
                f"cannot {what} {self.vertex_label} + {self.fragment_label}:\n"
                + _explain(stages, str(exc))
            ) from None

    def release(self, ctx: moderngl.Context) -> None:
        """Drop the program compiled for ``ctx``."""
        cached = self._programs.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()


class ComputeShader:
    """A GLSL compute program, compiled lazily per GL context: ``source`` is the text of
    ``label`` (a file name for messages); ``defines`` (name -> value) are set after the
    ``#version`` line (line numbers in errors stay those of the file).
    ``ComputeShader.from_package("sinewy.anim", "shaders/mixer.comp")`` reads package data."""

    def __init__(self, label: str, source: str, defines: dict[str, object] | None = None) -> None:
        head, newline, rest = source.partition("\n")
        if not head.startswith("#version"):
            raise ShaderError(f"{label}:1: a compute shader starts with its #version line")
        lines = "".join(f"#define {name} {value}\n" for name, value in (defines or {}).items())
        self.label = label
        self.file_source = source  # what error messages quote
        self.source = f"{head}{newline}{lines}#line 2\n{rest}"
        self._programs: dict[int, tuple[moderngl.Context, moderngl.ComputeShader]] = {}

    @classmethod
    def from_package(cls, package: str, name: str, defines: dict[str, object] | None = None
                     ) -> ComputeShader:
        """The compute shader ``name`` shipped as data of ``package``."""
        resource = resources.files(package) / name
        label = f"{package.replace('.', '/')}/{name}"
        return cls(label, resource.read_text(encoding="utf-8"), defines)

    def program(self, ctx: moderngl.Context) -> moderngl.ComputeShader:
        """The compiled program for ``ctx``; ShaderError naming the file and line."""
        cached = self._programs.get(id(ctx))
        if cached is not None and cached[0] is ctx:
            return cached[1]
        try:
            program = ctx.compute_shader(self.source)
        except moderngl.Error as exc:
            raise ShaderError(f"cannot compile {self.label}:\n"
                              + _explain({"compute": (self.label, self.file_source)}, str(exc))
                              ) from None
        self._programs[id(ctx)] = (ctx, program)
        return program

    def release(self, ctx: moderngl.Context) -> None:
        """Drop the program compiled for ``ctx``."""
        cached = self._programs.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()


def require_inputs(
    shader: Shader, program: moderngl.Program, names: tuple[str, ...], kind: str
) -> None:
    """Raise ShaderError unless ``program`` has every uniform and input in ``names`` that the
    ``kind`` ("mesh" or "sprite") renderer sets (the compiler drops declared but unused ones)."""
    missing = [name for name in names if name not in program]
    if missing:
        raise ShaderError(
            f"{shader.vertex_label} + {shader.fragment_label}: a {kind} shader must declare and "
            f"use {missing}, as sinewy/render/shaders/{kind}.vert does"
        )


def mesh_shader() -> Shader:
    """The default lit mesh shader."""
    return Shader("mesh.vert", "mesh.frag")


def sprite_shader() -> Shader:
    """The default instanced sprite shader."""
    return Shader("sprite.vert", "sprite.frag")
