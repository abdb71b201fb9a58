"""The reference render path, as in the tutorial: glBegin(GL_TRIANGLES), per corner a color,
texture coordinates (textured meshes only) and a position, then glEnd.

Three streams send the same float32 values inside the same glBegin/glEnd, so they draw
identical pixels (a test compares them); they differ in how many Python-to-C calls a
corner costs, which is what immediate mode costs from Python:

- "tutorial": the tutorial's literal glColor3f(r, g, b), glTexCoord2f(u, v), glVertex3f(x, y, z),
  floats from Python lists (3 calls and 8 float arguments per textured corner);
- "pointers": glColor3fv, glTexCoord2fv, glVertex3fv given addresses into the float32 arrays,
  driven by `map` (3 calls per corner, no Python loop body);
- "compiled" (the default): glArrayElement(i) per corner made by a compiled loop
  (`app.gl.element_loop`, numba), no Python-to-C call per corner;
- "elements": the same glArrayElement(i) calls, one ctypes call each from Python, the client
  arrays pointing at the float32 arrays, so the driver fetches color, uv and position itself.

Every per-corner call goes straight to the driver's entry point through ctypes (PyOpenGL's
wrappers add about 14 % a call): no error check per call, which is where none is allowed anyway
(glGetError is an error between glBegin and glEnd); glBegin, glEnd and the state around them are
PyOpenGL's, whose glEnd checks for errors once per draw.
"""

from __future__ import annotations

import collections
import ctypes
import operator
from collections.abc import Callable

import numpy as np
from OpenGL import GL
from OpenGL.platform import PLATFORM

import lighting
from app.model.scene import IMMEDIATE_STREAMS

_consume = collections.deque(maxlen=0).extend  # runs an iterator to its end in C, keeping nothing


def _entry(name: str, *argtypes: type) -> Callable:
    """The driver's own entry point `name`, a fresh ctypes function with these argument types.
    None given: integers pass as C ints without ctypes converting them (about half the cost)."""
    function = PLATFORM.GL[name]
    function.restype = None
    if argtypes:
        function.argtypes = argtypes
    return function


_FLOATS = (ctypes.c_float,) * 3
_color3f, _texcoord2f, _vertex3f = (
    _entry("glColor3f", *_FLOATS),
    _entry("glTexCoord2f", *_FLOATS[:2]),
    _entry("glVertex3f", *_FLOATS),
)
_color3fv, _texcoord2fv, _vertex3fv = (
    _entry(n, ctypes.c_void_p) for n in ("glColor3fv", "glTexCoord2fv", "glVertex3fv")
)
_array_element = _entry("glArrayElement")
_ARRAY_ELEMENT_ADDRESS = ctypes.cast(_array_element, ctypes.c_void_p).value


class _Corners:
    """What one glBegin/glEnd draws: float32 arrays per vertex (positions, uvs or None, colors)
    and the vertex of each corner, in drawing order. The arrays never move, so the addresses the
    pointer stream uses are taken once; each stream's Python-side copy is made on its first use
    (the colors' again after `set_colors`)."""

    def __init__(self, positions: np.ndarray, uvs: np.ndarray | None, corners: np.ndarray) -> None:
        self.positions = np.ascontiguousarray(positions, dtype=np.float32)
        self.uvs = None if uvs is None else np.ascontiguousarray(uvs, dtype=np.float32)
        self.colors = np.zeros_like(self.positions)
        self.corners = np.array(corners, dtype=np.int64)  # its own, writable: the compiled loop's one signature
        self._corner_list: list[int] | None = None
        self._calls: tuple[list[Callable], list[int]] | None = None
        self._floats: tuple[list[float], list[float] | None] | None = None
        self._color_floats: list[float] | None = None

    def set_colors(self, colors: np.ndarray, repeat: int = 1) -> None:
        """Take new colors: (N / repeat, 3), each for `repeat` consecutive vertices of the arrays."""
        np.copyto(self.colors.reshape(-1, repeat, 3), colors[:, None, :], casting="same_kind")
        self._color_floats = None

    def emit_elements(self) -> None:
        if self._corner_list is None:
            self._corner_list = self.corners.tolist()
        self._with_client_arrays(lambda: _consume(map(_array_element, self._corner_list)))

    def emit_compiled(self) -> None:
        from app.gl.element_loop import array_elements  # numba: imported when this stream is first drawn

        self._with_client_arrays(lambda: array_elements(_ARRAY_ELEMENT_ADDRESS, self.corners))

    def _with_client_arrays(self, send_corners: Callable[[], None]) -> None:
        """glBegin, `send_corners()` (glArrayElement per corner), glEnd, with the client arrays set to ours."""
        arrays = [
            (GL.GL_COLOR_ARRAY, GL.glColorPointer, self.colors),
            (GL.GL_VERTEX_ARRAY, GL.glVertexPointer, self.positions),
        ]
        if self.uvs is not None:
            arrays.append((GL.GL_TEXTURE_COORD_ARRAY, GL.glTexCoordPointer, self.uvs))
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)  # the pointers are client memory, not offsets into a buffer
        for kind, pointer, data in arrays:
            GL.glEnableClientState(kind)
            pointer(data.shape[1], GL.GL_FLOAT, 0, data)
        GL.glBegin(GL.GL_TRIANGLES)
        send_corners()
        GL.glEnd()
        for kind, _, _ in arrays:
            GL.glDisableClientState(kind)

    def emit_pointers(self) -> None:
        if self._calls is None:
            self._calls = self._pointer_calls()
        functions, addresses = self._calls
        GL.glBegin(GL.GL_TRIANGLES)
        _consume(map(operator.call, functions, addresses))
        GL.glEnd()

    def _pointer_calls(self) -> tuple[list[Callable], list[int]]:
        """The pointer stream's calls in order: a function and its argument, the address of
        one vertex's color, uv or position (the arrays are C-contiguous float32)."""
        sources = [(_color3fv, self.colors), (_texcoord2fv, self.uvs), (_vertex3fv, self.positions)]
        sources = [(function, data) for function, data in sources if data is not None]
        addresses = np.stack([data.ctypes.data + data.strides[0] * self.corners for _, data in sources], axis=1)
        return [function for function, _ in sources] * len(self.corners), addresses.ravel().tolist()

    def emit_tutorial(self) -> None:
        if self._floats is None:
            uvs = None if self.uvs is None else self.uvs[self.corners].ravel().tolist()
            self._floats = (self.positions[self.corners].ravel().tolist(), uvs)
        if self._color_floats is None:
            self._color_floats = self.colors[self.corners].ravel().tolist()
        positions, uvs = self._floats
        color, texcoord, vertex = _color3f, _texcoord2f, _vertex3f
        c, p = iter(self._color_floats), iter(positions)
        GL.glBegin(GL.GL_TRIANGLES)
        if uvs is None:
            for r, g, b, x, y, z in zip(c, c, c, p, p, p, strict=True):
                color(r, g, b)
                vertex(x, y, z)
        else:
            t = iter(uvs)
            for r, g, b, u, v, x, y, z in zip(c, c, c, t, t, p, p, p, strict=True):
                color(r, g, b)
                texcoord(u, v)
                vertex(x, y, z)
        GL.glEnd()


#: How each stream draws a set of corners: each stream's `emit_` method, by its name.
_EMIT: dict[str, Callable[[_Corners], None]] = {
    stream: getattr(_Corners, f"emit_{stream}") for stream in IMMEDIATE_STREAMS
}
#: The stream names; the first is the default.
STREAMS = IMMEDIATE_STREAMS


class ImmediateRenderer:
    """Draws a mesh corner by corner in legacy immediate mode, with per-vertex colors (`draw`)
    or one color per triangle, untextured (`draw_flat`, the error heat map); colors are float32
    in [0, 1]. `stream` (one of STREAMS) says which per-corner calls send the corners."""

    name = "immediate"

    def __init__(self, mesh: lighting.Mesh, textured: bool, stream: str = STREAMS[0]) -> None:
        if stream not in STREAMS:
            raise ValueError(f"stream: expected one of {', '.join(STREAMS)}, got {stream!r}")
        self.stream = stream
        self._emit = _EMIT[stream]
        frame = mesh.frame
        self._local = np.stack([frame.x, frame.y, frame.z], axis=1)
        self._triangles = mesh.triangles
        uvs = mesh.uvs if textured else None
        self._lit = _Corners(self._local, uvs, mesh.triangles.ravel())
        self._lit_ready = False
        self._flat: _Corners | None = None  # per corner, built on the first flat draw

    def draw(self, colors: np.ndarray, changed: bool) -> None:
        """Draw the mesh with (V, 3) vertex `colors`; taken in again only when `changed`
        (the first draw always takes them)."""
        if changed or not self._lit_ready:
            self._lit.set_colors(colors)
            self._lit_ready = True
        self._emit(self._lit)

    def draw_flat(self, colors: np.ndarray, changed: bool) -> None:
        """Draw triangle t all in (F, 3) `colors[t]`, without texture coordinates; the corner
        colors are prepared again only when `changed` (the first flat draw always prepares them)."""
        first = self._flat is None
        if first:
            corners = self._triangles.ravel()
            self._flat = _Corners(self._local[corners], None, np.arange(len(corners)))
        if changed or first:
            self._flat.set_colors(colors, repeat=3)
        self._emit(self._flat)

    def delete(self) -> None:
        """Nothing to free: the data lives in numpy arrays and Python lists."""
