"""Models: vertex and index data from numpy arrays, uploaded to the GPU on first use."""

from __future__ import annotations

from collections.abc import Mapping

import moderngl
import numpy as np
from sinewy.core.errors import SinewyError
from sinewy.render.culling import bounding_sphere


class ModelError(SinewyError, ValueError):
    """Vertex or index data with the wrong shape, type or range."""


class Model:
    """Vertex attributes (name -> (V, k) float32 array) and optional triangle indices.

    Attribute ``"position"`` feeds the shader input ``in_position``, ``"normal"`` ``in_normal``
    and so on; a shader's inputs that the model lacks are an error, attributes the shader does
    not use are skipped. The data is interleaved into one vertex buffer.
    """

    def __init__(
        self,
        attributes: Mapping[str, np.ndarray],
        indices: np.ndarray | None = None,
        *,
        name: str = "model",
    ) -> None:
        if "position" not in attributes:
            raise ModelError(f"{name}: attribute 'position' is required")
        count = None
        columns: list[np.ndarray] = []
        self.layout: dict[str, int] = {}
        for key, values in attributes.items():
            array = np.asarray(values, dtype=np.float32)
            if array.ndim == 1:
                array = array[:, None]
            if array.ndim != 2 or not 1 <= array.shape[1] <= 4:
                raise ModelError(
                    f"{name}: attribute {key!r} has shape {np.shape(values)}, expected (V, 1..4)"
                )
            if count is not None and array.shape[0] != count:
                raise ModelError(
                    f"{name}: attribute {key!r} has {array.shape[0]} vertices, expected {count}"
                )
            if not np.all(np.isfinite(array)):
                raise ModelError(f"{name}: attribute {key!r} holds NaN or infinite values")
            count = array.shape[0]
            self.layout[key] = array.shape[1]
            columns.append(array)
        self.name = name
        #: (centre, radius) of a sphere holding the positions, for culling
        self.sphere = bounding_sphere(columns[list(attributes).index("position")][:, :3])
        self.vertex_count = int(count or 0)
        self.vertices = np.ascontiguousarray(np.concatenate(columns, axis=1))
        self.indices: np.ndarray | None = None
        if indices is not None:
            index_array = np.asarray(indices)
            if index_array.ndim != 1 or index_array.dtype.kind not in "iu":
                raise ModelError(
                    f"{name}: indices have shape {index_array.shape} and dtype {index_array.dtype},"
                    " expected a 1-D integer array"
                )
            if index_array.size % 3:
                raise ModelError(f"{name}: {index_array.size} indices, expected a multiple of 3")
            if index_array.size and (
                index_array.min() < 0 or index_array.max() >= self.vertex_count
            ):
                bad = int(np.flatnonzero((index_array < 0) | (index_array >= self.vertex_count))[0])
                raise ModelError(
                    f"{name}: index {bad} is {int(index_array[bad])}, "
                    f"expected 0..{self.vertex_count - 1}"
                )
            self.indices = index_array.astype(np.uint32)
        self._gpu: dict[int, tuple[moderngl.Context, moderngl.Buffer, moderngl.Buffer | None]] = {}

    def __repr__(self) -> str:
        return f"Model({self.name!r}, {self.vertex_count} vertices, layout {self.layout})"

    def buffers(self, ctx: moderngl.Context) -> tuple[moderngl.Buffer, moderngl.Buffer | None]:
        """The vertex buffer and index buffer (None when unindexed) in ``ctx``."""
        cached = self._gpu.get(id(ctx))
        if cached is None or cached[0] is not ctx:
            vbo = ctx.buffer(self.vertices.tobytes())
            ibo = None if self.indices is None else ctx.buffer(self.indices.tobytes())
            cached = (ctx, vbo, ibo)
            self._gpu[id(ctx)] = cached
        return cached[1], cached[2]

    def vertex_format(self, program: moderngl.Program) -> tuple[str, list[str]]:
        """The moderngl buffer format and attribute names for the inputs ``program`` uses."""
        parts: list[str] = []
        names: list[str] = []
        for key, width in self.layout.items():
            attribute = f"in_{key}"
            if attribute in program:
                parts.append(f"{width}f")
                names.append(attribute)
            else:
                parts.append(f"{width * 4}x")
        return " ".join(parts), names

    @classmethod
    def cube(cls, size: float = 1.0) -> Model:
        """An axis-aligned cube centred on the origin, with face normals and uvs."""
        half = size / 2
        positions, normals, uvs, indices = [], [], [], []
        for axis in range(3):
            for sign in (1.0, -1.0):
                normal = np.zeros(3)
                normal[axis] = sign
                u_axis = np.zeros(3)
                u_axis[(axis + 1) % 3] = 1.0
                v_axis = np.cross(normal, u_axis)
                base = len(positions)
                for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    positions.append((normal + du * u_axis + dv * v_axis) * half)
                    normals.append(normal)
                    uvs.append(((du + 1) / 2, (dv + 1) / 2))
                indices += [base, base + 1, base + 2, base, base + 2, base + 3]
        return cls(
            {"position": positions, "normal": normals, "uv": uvs},
            np.array(indices, np.uint32),
            name="cube",
        )

    @classmethod
    def plane(cls, size: float = 1.0) -> Model:
        """A square in the XZ plane facing +Y, centred on the origin."""
        h = size / 2
        positions = [(-h, 0, h), (h, 0, h), (h, 0, -h), (-h, 0, -h)]
        return cls(
            {
                "position": positions,
                "normal": [(0, 1, 0)] * 4,
                "uv": [(0, 0), (1, 0), (1, 1), (0, 1)],
            },
            np.array([0, 1, 2, 0, 2, 3], np.uint32),
            name="plane",
        )

    @classmethod
    def sphere(cls, radius: float = 0.5, segments: int = 24, rings: int = 12) -> Model:
        """A UV sphere centred on the origin."""
        theta = np.linspace(0, np.pi, rings + 1)[:, None]
        phi = np.linspace(0, 2 * np.pi, segments + 1)[None, :]
        normals = np.stack(
            np.broadcast_arrays(
                np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)
            ),
            axis=-1,
        ).reshape(-1, 3)
        u, v = np.meshgrid(np.linspace(0, 1, segments + 1), np.linspace(1, 0, rings + 1))
        uvs = np.stack([u.ravel(), v.ravel()], axis=1)
        row = segments + 1
        quads = [
            (r * row + s, (r + 1) * row + s, (r + 1) * row + s + 1, r * row + s + 1)
            for r in range(rings)
            for s in range(segments)
        ]
        indices = np.array([(a, b, c, a, c, d) for a, b, c, d in quads], np.uint32).ravel()
        attributes = {"position": normals * radius, "normal": normals, "uv": uvs}
        return cls(attributes, indices, name="sphere")

    def release(self, ctx: moderngl.Context) -> None:
        """Free this model's buffers in ``ctx``."""
        cached = self._gpu.pop(id(ctx), None)
        if cached is not None:
            cached[1].release()
            if cached[2] is not None:
                cached[2].release()
