"""What the viewer turns on for a context, decided from its version and extension strings (no window),
and the scene's fallback to immediate mode where the arrays path cannot run."""

from __future__ import annotations

import pytest

from app.gl.capabilities import Features
from app.model.scene import AUTO_IMMEDIATE_MAX_TRIANGLES, Scene
from tests.builders import floor_mesh

MESA_4_5 = Features("4.5 (Compatibility Profile) Mesa 22.3.6", "llvmpipe", "4.50")
MACOS_2_1 = Features("2.1 APPLE-20.1.2", "Apple M1", "1.20")
INDIRECT_1_4 = Features("1.4 (2.1 Mesa 22.3.6)", "llvmpipe", None, frozenset({"GL_SGIS_generate_mipmap"}))


def test_a_modern_context_has_everything_and_imgui_bundles_renderer():
    f = MESA_4_5
    assert f.programmable_panel and f.depth_clamp
    assert f.arrays_off is None and f.exact_view_off is None


def test_a_2_1_legacy_context_has_buffers_and_the_per_pixel_view_but_not_the_programmable_panel():
    f = MACOS_2_1
    assert not f.programmable_panel and not f.depth_clamp
    assert f.arrays_off is None and f.exact_view_off is None


def test_a_1_4_context_without_the_buffer_extension_turns_arrays_and_the_per_pixel_view_off_saying_why():
    arrays, exact = INDIRECT_1_4.arrays_off, INDIRECT_1_4.exact_view_off
    assert arrays == (
        "arrays path off: it needs OpenGL 1.5 or GL_ARB_vertex_buffer_object, "
        "the driver offers OpenGL 1.4 (2.1 Mesa 22.3.6); drawing in immediate mode"
    )
    assert exact.startswith("per-pixel view off: it needs OpenGL 2.0 with GLSL 1.20") and "GLSL none" in exact


@pytest.mark.parametrize(
    "extensions, depth_clamp, arrays",
    [
        (set(), False, False),
        ({"GL_ARB_depth_clamp"}, True, False),
        ({"GL_NV_depth_clamp", "GL_ARB_vertex_buffer_object"}, True, True),
    ],
)
def test_an_extension_gives_a_1_3_context_what_a_later_version_has_built_in(extensions, depth_clamp, arrays):
    f = Features("1.3 Vendor", "gpu", None, frozenset(extensions))
    assert (f.depth_clamp, f.arrays_off is None) == (depth_clamp, arrays)


@pytest.mark.parametrize(
    "version, glsl, programmable",
    [("3.3 Mesa", "3.30", True), ("3.2 Mesa", "1.50", False), ("3.3 Mesa", "1.50", False), ("4.6", None, False)],
)
def test_imgui_bundles_renderer_is_chosen_only_with_the_version_and_glsl_its_shaders_need(version, glsl, programmable):
    assert Features(version, "gpu", glsl).programmable_panel is programmable


def test_the_summary_names_version_glsl_and_renderer():
    assert MACOS_2_1.summary() == "OpenGL 2.1 APPLE-20.1.2, GLSL 1.20 on Apple M1"
    assert INDIRECT_1_4.summary() == "OpenGL 1.4 (2.1 Mesa 22.3.6), no GLSL on llvmpipe"


def test_with_arrays_off_a_large_mesh_draws_in_immediate_mode_and_auto_says_so():
    scene = Scene(floor_mesh(40))
    assert scene.tessellation.authored.triangle_count > AUTO_IMMEDIATE_MAX_TRIANGLES
    assert scene.render_path == "arrays"
    scene.turn_off_render_path("arrays", "arrays path off: no buffers")
    assert (scene.render_path, scene.auto_render_path, scene.render_forced) == ("immediate", "immediate", False)
    assert scene.auto_render_reason == "auto: immediate, the one path this OpenGL context draws"
    assert scene.notice is None  # nothing forced: the panel's render section says why
    scene.set_render_path("arrays")
    assert scene.render_path == "immediate" and not scene.render_forced
    assert scene.notice.text == "arrays path off: no buffers" and scene.notice.error
    scene.set_render_path("immediate")
    assert scene.render_path == "immediate" and scene.render_forced


def test_a_render_path_forced_to_arrays_falls_back_with_the_reason_in_the_notice():
    scene = Scene(floor_mesh(2), render="arrays")
    scene.turn_off_render_path("arrays", "arrays path off: no buffers")
    assert scene.render_path == "immediate" and not scene.render_forced
    assert scene.notice.text == "arrays path off: no buffers"


def test_a_new_level_of_a_scene_without_arrays_stays_in_immediate_mode():
    scene = Scene(floor_mesh(2))
    scene.turn_off_render_path("arrays", "off")
    assert scene.set_tessellation(0.1)  # subdivided beyond the automatic choice's limit
    assert scene.mesh.triangle_count > AUTO_IMMEDIATE_MAX_TRIANGLES and scene.render_path == "immediate"
