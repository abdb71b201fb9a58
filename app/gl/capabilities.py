"""What the current OpenGL context offers beyond the viewer's minimum (`app.gl.window`), and what is off without it.

Decided from GL_VERSION and GL_EXTENSIONS as the OpenGL specification defines them, never
from the presence of an entry point: Mesa resolves every function whatever version it
reports (under MESA_GL_VERSION_OVERRIDE=1.4 glGenBuffers is still there). `Features` is
plain data, so the decisions are tested from strings; `current_features()` reads the
current context once, when the viewer opens it.
"""

from __future__ import annotations

from dataclasses import dataclass

from OpenGL import GL

from app.gl.imgui_fixed import Version, gl_string, version_tuple
from app.gl.render_exact import missing_support

#: Buffer objects (the arrays path): core in OpenGL 1.5, before that an extension.
BUFFERS = ((1, 5), ("GL_ARB_vertex_buffer_object",))
#: GL_DEPTH_CLAMP (markers not clipped by the near and far planes): core in 3.2; NV's enum is the same.
DEPTH_CLAMP = ((3, 2), ("GL_ARB_depth_clamp", "GL_NV_depth_clamp"))
#: imgui-bundle's own panel renderer: "#version 330" shaders and vertex array objects. Not needed (the
#: fixed-function one draws the same pixels everywhere) but preferred where it runs: 6 % faster on llvmpipe.
PROGRAMMABLE_PANEL_GL, PROGRAMMABLE_PANEL_GLSL = (3, 3), (3, 30)


@dataclass(frozen=True)
class Features:
    """One context's version strings and extensions, and what they allow."""

    version: str  # GL_VERSION, e.g. "2.1 Mesa 22.3.6"
    renderer: str  # GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    glsl: str | None = None  # GL_SHADING_LANGUAGE_VERSION; None below OpenGL 2.0
    extensions: frozenset[str] = frozenset()

    def has(self, need: tuple[Version, tuple[str, ...]]) -> bool:
        """The context's version reaches need[0], or it lists one of the extensions need[1]."""
        version, extensions = need
        found = version_tuple(self.version)
        return (found is not None and found >= version) or not self.extensions.isdisjoint(extensions)

    @property
    def depth_clamp(self) -> bool:
        return self.has(DEPTH_CLAMP)

    @property
    def programmable_panel(self) -> bool:
        """imgui-bundle's programmable renderer runs here (else `app.gl.imgui_fixed` draws the panel)."""
        glsl = version_tuple(self.glsl or "")
        return self.has((PROGRAMMABLE_PANEL_GL, ())) and glsl is not None and glsl >= PROGRAMMABLE_PANEL_GLSL

    @property
    def arrays_off(self) -> str | None:
        """Why the arrays render path cannot run here (None: it can)."""
        if self.has(BUFFERS):
            return None
        return (
            "arrays path off: it needs OpenGL 1.5 or GL_ARB_vertex_buffer_object, "
            f"the driver offers OpenGL {self.version}; drawing in immediate mode"
        )

    @property
    def exact_view_off(self) -> str | None:
        """Why the per-pixel view cannot run here (None: it can): GLSL 1.20 is needed."""
        return missing_support(self.version, self.glsl or "")

    def summary(self) -> str:
        """The context in one line, for the panel: "OpenGL 2.1 Mesa 22.3.6, GLSL 1.20 on llvmpipe"."""
        glsl = f", GLSL {self.glsl}" if self.glsl else ", no GLSL"
        return f"OpenGL {self.version}{glsl} on {self.renderer}"


def _extensions(version: Version | None) -> frozenset[str]:
    """GL_EXTENSIONS: one string before 3.0, indexed from 3.0 on (the one string is gone in core profiles)."""
    if version is not None and version >= (3, 0):
        count = int(GL.glGetIntegerv(GL.GL_NUM_EXTENSIONS))
        return frozenset(GL.glGetStringi(GL.GL_EXTENSIONS, k).decode(errors="replace") for k in range(count))
    return frozenset((gl_string(GL.GL_EXTENSIONS) or "").split())


def current_features() -> Features:
    """The current context's features."""
    version = gl_string(GL.GL_VERSION) or "?"
    return Features(
        version=version,
        renderer=gl_string(GL.GL_RENDERER) or "?",
        glsl=gl_string(GL.GL_SHADING_LANGUAGE_VERSION),
        extensions=_extensions(version_tuple(version)),
    )
