"""The per-pixel view: the lighting formula evaluated at every fragment by a GLSL 1.20 shader.

What `lighting.gouraud_error` calls the exact color, drawn: per fragment, the
interpolated float32 position in the mesh's `ShadingFrame` and the normalised
interpolated normal go through ambient + Σ c·att·ndotl, clamped to [0, 1],
times the texel (GL_MODULATE). Lights are placed in the frame by the core's own
`reaching_lights` (which culls, as the engine does, the disabled ones and those
whose sphere misses the mesh box, and takes far lights as a direction), and each
light's terms follow the core's formula, `lighting.shading.kernels.attenuated_cosine`:
d == 0 gives the light's full color, a far light is its direction and the attenuation
at the mesh centre; a normal that interpolates to zero faces nowhere and gets ambient only.

The geometry comes from an `ArraysRenderer` built with normals (the arrays
path's client arrays: gl_Vertex, gl_Normal, gl_MultiTexCoord0 and gl_Color, the
vertex-lit colors), transformed with ftransform() so that every fragment and its
depth are the fixed-function pipeline's. The same program draws:
- exact: the exact colors (`ExactView.draw("exact", ...)`);
- difference: max over r, g, b of |vertex color·texel - exact·texel|, through
  the heat map's ramp (`app.model.heatmap.STOPS`) from 0 to `top` (`ExactView.draw("difference", ...)`);
- split: `draw_split` shows any two draws left and right of a divider with
  glScissor, so the vertex half is the normal vertex view's own draw, pixel for pixel.

A pass holds `lights_per_pass` lights (uniform arrays). Exact views with more
lights reaching the mesh take further passes: each adds its lights untextured
(blending is additive, depth GL_EQUAL: the sum of non-negative terms, clamped
at each pass, is the clamped sum), then one pass multiplies by the texel; each
pass rounds to the framebuffer's 8 bits. The difference view needs the whole
sum in one fragment: beyond one pass it compares the first `lights_per_pass`
lights and says so in `notice`.

Needs OpenGL 2.0 and GLSL 1.20 (so it runs on 2.1 legacy contexts); where the
driver lacks them, `open_exact_view` returns the reason instead of a view.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from OpenGL import GL

import lighting
from app.gl.gl_view import draw_mesh
from app.gl.imgui_fixed import gl_string, version_tuple
from app.gl.render_arrays import ArraysRenderer
from app.gl.texture import Texture
from app.model.heatmap import STOPS
from lighting.light import PointLight, color_vector
from lighting.shading.compiled import kernels
from lighting.shading.shade import ShadeStats, light_table, reaching_lights

#: OpenGL and GLSL the shader needs: GLSL 1.20 (OpenGL 2.1) for const arrays; 2.1 legacy
#: contexts (macOS, old drivers) have it.
NEEDED_GL = (2, 0)
NEEDED_GLSL = (1, 20)
#: Lights in one pass: more than a room rig reaching one mesh, small enough for any driver's
#: uniform space (2 vec4 each); more lights take further passes.
MAX_LIGHTS_PER_PASS = 32
#: Uniform components the shader uses besides the lights' (ambient, mode, flags, top, sampler).
OTHER_UNIFORM_COMPONENTS = 16
#: What the fragment shader outputs (uniform u_mode).
MODE_EXACT = 0  # clamp(exact) * texel
MODE_LIGHT = 1  # clamp(exact), untextured: one additive pass of several
MODE_TEXEL = 2  # the texel alone: the multiplying pass after several
MODE_DIFFERENCE = 3  # heat(max rgb |clamp(vertex)·texel - clamp(exact)·texel| / top)
#: What `ExactView.draw` shows.
VIEWS = ("exact", "difference")

VERTEX_SHADER = """#version 120
varying vec3 v_position;  // frame units (ShadingFrame), float32
varying vec3 v_normal;
void main() {
    v_position = gl_Vertex.xyz;
    v_normal = gl_Normal;
    gl_FrontColor = gl_Color;
    gl_TexCoord[0] = gl_MultiTexCoord0;
    gl_Position = ftransform();  // invariant with the fixed-function pipeline: same fragments, same depth
}
"""

FRAGMENT_SHADER = """#version 120
const int LIGHTS = {lights};
const int STOP_COUNT = {stop_count};
const vec3 STOPS[STOP_COUNT] = vec3[STOP_COUNT]({stops});
// xyz: the light in frame units, w = 1; or, far (w = 0): its unit direction from the mesh centre
uniform vec4 u_light_position[LIGHTS];
// rgb: the light's color; a: 1 / radius in frame units, or, far: the attenuation at the mesh centre
uniform vec4 u_light_color[LIGHTS];
uniform int u_light_count;
uniform vec3 u_ambient;
uniform int u_mode;
uniform bool u_textured;
uniform sampler2D u_texture;
uniform float u_top;
varying vec3 v_position;
varying vec3 v_normal;

vec3 exact_light(vec3 p, vec3 n) {{
    vec3 rgb = u_ambient;
    float len = length(n);
    if (len == 0.0) return rgb;  // faces nowhere: ambient only
    n /= len;
    for (int k = 0; k < LIGHTS; ++k) {{
        if (k >= u_light_count) break;
        vec4 q = u_light_position[k];
        vec4 c = u_light_color[k];
        float factor;
        if (q.w == 0.0) {{
            factor = max(dot(n, q.xyz), 0.0) * c.a;
        }} else {{
            vec3 to_light = q.xyz - p;
            float d = length(to_light);
            float ndotl = d > 0.0 ? clamp(dot(n, to_light) / d, 0.0, 1.0) : 1.0;  // on the light: full color
            factor = ndotl * max(1.0 - d * c.a, 0.0);
        }}
        rgb += c.rgb * factor;
    }}
    return rgb;
}}

vec3 heat(float value) {{
    float t = u_top > 0.0 ? clamp(value / u_top, 0.0, 1.0) : 0.0;
    float x = t * float(STOP_COUNT - 1);
    int i = int(min(floor(x), float(STOP_COUNT - 2)));
    return mix(STOPS[i], STOPS[i + 1], x - float(i));
}}

void main() {{
    vec4 texel = u_textured ? texture2D(u_texture, gl_TexCoord[0].st) : vec4(1.0);
    vec3 exact = clamp(exact_light(v_position, v_normal), 0.0, 1.0);
    if (u_mode == {light}) {{
        gl_FragColor = vec4(exact, 1.0);
    }} else if (u_mode == {texel}) {{
        gl_FragColor = texel;
    }} else if (u_mode == {difference}) {{
        vec3 gap = abs(clamp(gl_Color.rgb, 0.0, 1.0) * texel.rgb - exact * texel.rgb);
        gl_FragColor = vec4(heat(max(gap.r, max(gap.g, gap.b))), 1.0);
    }} else {{
        gl_FragColor = vec4(exact * texel.rgb, texel.a);
    }}
}}
"""


class ShaderError(RuntimeError):
    """The per-pixel view cannot run here; the message says why."""


def missing_support(gl_version: str, glsl_version: str, has_shaders: bool = True) -> str | None:
    """Why the per-pixel view cannot run on a context with these GL_VERSION and
    GL_SHADING_LANGUAGE_VERSION strings (None: it can)."""
    gl, glsl = version_tuple(gl_version), version_tuple(glsl_version)
    if has_shaders and gl is not None and gl >= NEEDED_GL and glsl is not None and glsl >= NEEDED_GLSL:
        return None
    found = f"OpenGL {gl_version or '?'} with GLSL {glsl_version or 'none'}"
    return (
        f"per-pixel view off: it needs OpenGL {NEEDED_GL[0]}.{NEEDED_GL[1]} with GLSL "
        f"{NEEDED_GLSL[0]}.{NEEDED_GLSL[1]}, the driver offers {found}"
    )


def fitting_lights_per_pass() -> int:
    """How many lights one pass holds on the current context: its fragment uniform space, up to MAX_LIGHTS_PER_PASS."""
    components = int(GL.glGetIntegerv(GL.GL_MAX_FRAGMENT_UNIFORM_COMPONENTS))
    return max(1, min(MAX_LIGHTS_PER_PASS, (components - OTHER_UNIFORM_COMPONENTS) // 8))


def _compile(kind: int, source: str, name: str) -> int:
    shader = GL.glCreateShader(kind)
    GL.glShaderSource(shader, source)
    GL.glCompileShader(shader)
    if not GL.glGetShaderiv(shader, GL.GL_COMPILE_STATUS):
        raise _failed(GL.glGetShaderInfoLog(shader), GL.glDeleteShader, shader, f"its {name} shader did not compile")
    return shader


def _failed(log: bytes | str, delete: Callable[[int], None], handle: int, what: str) -> ShaderError:
    """Free the shader or program `handle` that failed; the error naming `what` and the log's first line."""
    delete(handle)
    text = log.decode(errors="replace") if isinstance(log, bytes) else str(log)
    first = next((line.strip() for line in text.splitlines() if line.strip()), "no log")
    return ShaderError(f"per-pixel view off: {what}: {first}")


def build_program(lights: int) -> int:
    """The linked program, its light arrays `lights` long; ShaderError saying why when it fails."""
    stops = ", ".join(f"vec3({r:.6f}, {g:.6f}, {b:.6f})" for r, g, b in STOPS)
    fragment_source = FRAGMENT_SHADER.format(
        lights=lights,
        stop_count=len(STOPS),
        stops=stops,
        light=MODE_LIGHT,
        texel=MODE_TEXEL,
        difference=MODE_DIFFERENCE,
    )
    vertex = _compile(GL.GL_VERTEX_SHADER, VERTEX_SHADER, "vertex")
    try:
        fragment = _compile(GL.GL_FRAGMENT_SHADER, fragment_source, "fragment")
    except ShaderError:
        GL.glDeleteShader(vertex)
        raise
    program = GL.glCreateProgram()
    for shader in (vertex, fragment):
        GL.glAttachShader(program, shader)
    GL.glLinkProgram(program)
    for shader in (vertex, fragment):
        GL.glDetachShader(program, shader)
        GL.glDeleteShader(shader)
    if not GL.glGetProgramiv(program, GL.GL_LINK_STATUS):
        raise _failed(GL.glGetProgramInfoLog(program), GL.glDeleteProgram, program, "its shader program did not link")
    return int(program)


class ExactView:
    """The program and the mesh's arrays (with normals) for the exact and difference views.

    `notice` says what the last draw left out (None: nothing); `stats` counts its lights
    as the engine does; `passes` is how many passes it took.
    """

    def __init__(self, mesh: lighting.Mesh, textured: bool, lights: int | None = None) -> None:
        self.mesh = mesh
        self.lights_per_pass = fitting_lights_per_pass() if lights is None else lights
        self.program = build_program(self.lights_per_pass)
        self._uniforms = {
            name: GL.glGetUniformLocation(self.program, name)
            for name in (
                "u_light_position",
                "u_light_color",
                "u_light_count",
                "u_ambient",
                "u_mode",
                "u_textured",
                "u_texture",
                "u_top",
            )
        }
        self.renderer = ArraysRenderer(mesh, textured, normals=True)
        self._positions = np.zeros((self.lights_per_pass, 4), dtype=np.float32)  # reused per pass
        self._colors = np.zeros((self.lights_per_pass, 4), dtype=np.float32)
        self._colors_stale = True  # vertex colors changed since last sent (the exact view does not need them)
        self.notice: str | None = None
        self.stats = ShadeStats()
        self.passes = 0

    def draw(
        self,
        view: str,
        lights: Sequence[PointLight],
        ambient: Sequence[float],
        colors: np.ndarray,
        changed: bool,
        texture: Texture | None,
        cull: bool,
        top: float = 0.0,
    ) -> None:
        """The mesh under `lights` and `ambient`, modulating `texture`, back faces culled if `cull`, as
        `view` (one of VIEWS) shows it: "exact", lit per pixel; "difference", per pixel the max over
        r, g, b of |vertex color·texel - exact·texel| in the heat map's colors, from 0 (COLD) to `top`
        (HOT; all COLD when `top` <= 0 or is not finite). `colors` are the vertex view's (V, 3) float32
        display colors, `changed` since the last draw (sent only when the difference view reads them).
        Call after `app.gl.gl_view.begin_scene`. ValueError for another view or a bad ambient or light."""
        if view not in VIEWS:
            raise ValueError(f"view: expected one of {', '.join(VIEWS)}, got {view!r}")
        ambient = color_vector(ambient, "ambient")
        chunks = self._chunks(lights)
        self._colors_stale |= changed
        GL.glUseProgram(self.program)
        GL.glPushAttrib(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        try:
            if view == "difference":
                self._draw_difference(chunks, ambient, colors, texture, cull, top)
            else:
                self._draw_exact(chunks, ambient, colors, texture, cull)
        finally:
            GL.glPopAttrib()
            GL.glUseProgram(0)

    def _draw_exact(
        self, chunks: list[list], ambient: Sequence[float], colors: np.ndarray, texture: Texture | None, cull: bool
    ) -> None:
        """One pass when the lights fit; else one additive pass per chunk, then the texel's."""
        self.notice = None
        self.passes = len(chunks) + (len(chunks) > 1 and texture is not None)
        if len(chunks) == 1:
            self._pass(chunks[0], ambient, MODE_EXACT, texture, cull, colors)
            return
        GL.glBlendFunc(GL.GL_ONE, GL.GL_ONE)
        for k, chunk in enumerate(chunks):
            self._pass(chunk, ambient if k == 0 else (0.0, 0.0, 0.0), MODE_LIGHT, None, cull, colors)
            if k == 0:  # the next passes add to exactly these fragments
                GL.glEnable(GL.GL_BLEND)
                GL.glDepthFunc(GL.GL_EQUAL)
                GL.glDepthMask(GL.GL_FALSE)
        if texture is not None:
            GL.glBlendFunc(GL.GL_DST_COLOR, GL.GL_ZERO)  # framebuffer *= texel
            self._pass([], ambient, MODE_TEXEL, texture, cull, colors)

    def _draw_difference(
        self,
        chunks: list[list],
        ambient: Sequence[float],
        colors: np.ndarray,
        texture: Texture | None,
        cull: bool,
        top: float,
    ) -> None:
        """One pass: the exact side needs the whole sum in one fragment (the first chunk's lights)."""
        self.notice = None
        if len(chunks) > 1:
            self.notice = (
                f"difference view: {sum(map(len, chunks))} lights reach the mesh, one pass holds "
                f"{self.lights_per_pass}: the others are left out of the exact side"
            )
        self.passes = 1
        GL.glUniform1f(self._uniforms["u_top"], float(top) if np.isfinite(top) else 0.0)
        self._pass(chunks[0], ambient, MODE_DIFFERENCE, texture, cull, colors)
        self._colors_stale = False

    def _chunks(self, lights: Sequence[PointLight]) -> list[list]:
        """The lights reaching the mesh, placed in its frame by the core, in passes of `lights_per_pass`."""
        self.stats = ShadeStats()
        frame = self.mesh.frame
        reaching = reaching_lights(frame, lights, *self.mesh.bounds, self.stats)
        size = self.lights_per_pass
        chunks = [reaching[k : k + size] for k in range(0, len(reaching), size)] or [[]]
        return chunks

    def _pass(
        self,
        chunk: list,
        ambient: Sequence[float],
        mode: int,
        texture: Texture | None,
        cull: bool,
        colors: np.ndarray,
    ) -> None:
        """One draw of the mesh with these lights (pairs of PointLight and its LocalLight) and mode;
        the vertex `colors` are sent only where the mode reads them and they changed."""
        rows = light_table(self.mesh.frame, chunk)  # as the kernels read them: the inverse radius clamped
        for k, (light, local) in enumerate(chunk):
            if local.far_direction is None:
                self._positions[k, :3], self._positions[k, 3] = local.position, 1.0
                self._colors[k, 3] = rows[k, kernels.INV_R]
            else:
                self._positions[k, :3], self._positions[k, 3] = local.far_direction, 0.0
                self._colors[k, 3] = local.far_attenuation
            self._colors[k, :3] = light.color
        u = self._uniforms
        GL.glUniform4fv(u["u_light_position"], self.lights_per_pass, self._positions)
        GL.glUniform4fv(u["u_light_color"], self.lights_per_pass, self._colors)
        GL.glUniform1i(u["u_light_count"], len(chunk))
        GL.glUniform3f(u["u_ambient"], *(float(a) for a in ambient))
        GL.glUniform1i(u["u_mode"], mode)
        GL.glUniform1i(u["u_textured"], int(texture is not None))
        GL.glUniform1i(u["u_texture"], 0)
        draw_mesh(self.renderer, colors, mode == MODE_DIFFERENCE and self._colors_stale, texture, cull)

    def delete(self) -> None:
        """Free the program and buffers (the context must be current)."""
        GL.glDeleteProgram(self.program)
        self.renderer.delete()


def current_support() -> str | None:
    """Why the per-pixel view cannot run on the current context (None: it can), without building it."""
    return missing_support(
        gl_string(GL.GL_VERSION) or "", gl_string(GL.GL_SHADING_LANGUAGE_VERSION) or "", bool(GL.glCreateShader)
    )


def open_exact_view(
    mesh: lighting.Mesh, textured: bool, lights: int | None = None
) -> tuple[ExactView | None, str | None]:
    """The per-pixel view of `mesh` on the current context, or None and the reason it cannot run
    (no shaders, too old a GLSL, a shader the driver refuses). `lights`: per pass (default: what fits)."""
    reason = current_support()
    if reason is not None:
        return None, reason
    try:
        return ExactView(mesh, textured, lights), None
    except ShaderError as e:
        return None, str(e)


def draw_split(divider: float, width: int, height: int, left: Callable[[], None], right: Callable[[], None]) -> None:
    """`left()` drawn left of framebuffer column `divider` (pixels from the left edge), `right()` from it on,
    in a width x height framebuffer: each draw is its own, only clipped (glScissor)."""
    x = round(min(max(float(divider), 0.0), float(width))) if np.isfinite(divider) else width // 2
    GL.glEnable(GL.GL_SCISSOR_TEST)
    try:
        for start, end, draw in ((0, x, left), (x, width, right)):
            if end > start:
                GL.glScissor(start, 0, end - start, height)
                draw()
    finally:
        GL.glDisable(GL.GL_SCISSOR_TEST)
