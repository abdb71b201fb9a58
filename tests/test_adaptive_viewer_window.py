"""The viewer's adaptive mode (A) and wireframe overlay (W), in a real window."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from app.model.scene import Scene
from lighting import Mesh, PointLight, gouraud_error, shade
from tests.builders import floor_mesh

SIZE = (640, 480)
TORCH = PointLight((0.8, 0.3, -0.6), (1.0, 0.9, 0.7), 1.0)


def floor_scene() -> Scene:
    scene = Scene(floor_mesh(cells=2, size=10.0), [TORCH], (0.1, 0.1, 0.1), aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


def test_a_turns_adaptive_mode_on_refining_the_floor_under_the_torch_and_off_back_to_the_authored_mesh(open_viewer):
    scene = floor_scene()
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    authored = scene.mesh
    viewer.on_char(ord("a"))
    viewer.step()
    assert scene.adaptive and scene.mesh.triangle_count > 10 * authored.triangle_count
    assert scene.tessellation.adaptive_stats.reached
    assert viewer.engine.mesh is scene.mesh  # the engine lights the adaptive mesh drawn
    refined = scene.mesh
    scene.lights[0] = dataclasses.replace(TORCH, position=(-2.5, 0.3, 2.0))  # moved across the floor
    viewer.step()
    assert scene.mesh is not refined and scene.tessellation.adaptive_stats.merges > 0
    viewer.on_char(ord("a"))
    viewer.step()
    assert not scene.adaptive and scene.mesh is authored


@pytest.mark.parametrize("view", ["vertex", "exact"])
@pytest.mark.parametrize("path", ["immediate", "arrays"])
def test_w_draws_the_triangles_edges_over_the_mesh_in_every_render_path_and_view(open_viewer, path, view):
    scene = floor_scene()
    scene.set_render_path(path)
    viewer = open_viewer(scene, SIZE)
    scene.set_adaptive(True)
    scene.set_view_mode(view)
    plain = viewer.screenshot().astype(int)
    viewer.on_char(ord("w"))
    wired = viewer.screenshot().astype(int)
    assert scene.wireframe
    lines = np.abs(plain - wired).max(axis=2) > 60  # lines inverting the floor under them
    assert lines.sum() > 500, lines.sum()
    near = lines[SIZE[1] // 4 : 3 * SIZE[1] // 4, SIZE[0] // 4 : 3 * SIZE[0] // 4].mean()
    far = np.concatenate([lines[: SIZE[1] // 8].ravel(), lines[-SIZE[1] // 8 :].ravel()]).mean()
    assert near > far  # denser where the torch's pool is refined, in the middle of the view
    viewer.on_char(ord("w"))
    np.testing.assert_array_equal(viewer.screenshot().astype(int), plain)  # and off again


@pytest.mark.parametrize("path", ["immediate", "arrays"])
def test_w_leaves_out_the_edges_of_faces_seen_from_behind_while_they_are_culled_and_draws_them_when_not(
    open_viewer, path
):
    floor = floor_mesh(cells=4, size=10.0)
    turned = Mesh(floor.positions, -floor.normals, floor.triangles[:, ::-1])  # seen from above: its back
    scene = Scene(turned, [TORCH], (0.1, 0.1, 0.1), aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    scene.set_render_path(path)
    viewer = open_viewer(scene, SIZE)
    plain = viewer.screenshot().astype(int)
    viewer.on_char(ord("w"))
    np.testing.assert_array_equal(viewer.screenshot().astype(int), plain)  # no cage of hidden faces
    scene.set_cull_back_faces(False)
    shown = viewer.screenshot().astype(int)
    viewer.on_char(ord("w"))
    lines = np.abs(shown - viewer.screenshot().astype(int)).max(axis=2) > 60
    assert lines.sum() > 500, lines.sum()  # the same faces' edges, once they are drawn


def test_dragging_a_light_in_adaptive_mode_shows_shade_of_the_drawn_mesh_each_frame_from_one_engine_kept(open_viewer):
    scene = floor_scene()
    viewer = open_viewer(scene, SIZE)
    scene.set_adaptive(True)
    viewer.step()
    engine = viewer.engine
    assert engine is scene.tessellation.adaptive_lighting
    meshes = {id(scene.mesh)}
    lit = []
    for k in range(12):
        x, y, z = TORCH.position
        scene.lights[0] = dataclasses.replace(TORCH, position=(x - 0.15 * (k + 1), y, z + 0.1 * (k + 1)))
        viewer.step()
        mesh = scene.mesh
        assert viewer.engine is engine  # not rebuilt for the new mesh
        assert viewer.mesh_draw.mesh is mesh  # the draw stage draws the refined mesh
        want = np.clip(shade(mesh, scene.lights, scene.ambient), 0.0, 1.0)
        np.testing.assert_allclose(viewer._display, want, rtol=1e-5, atol=1e-5)
        meshes.add(id(mesh))
        lit.append(engine.lit / mesh.vertex_count)
    assert len(meshes) > 6  # the mesh followed the light
    assert max(lit) < 0.9  # persisting vertices kept their colors: only what the move reached was lit
    viewer.on_char(ord("a"))
    viewer.step()
    assert not isinstance(viewer.engine, type(engine)) and viewer.engine.mesh is scene.mesh
    np.testing.assert_allclose(
        viewer._display, np.clip(shade(scene.mesh, scene.lights, scene.ambient), 0.0, 1.0), rtol=1e-5, atol=1e-5
    )


def test_the_heat_map_in_adaptive_mode_reads_the_error_of_the_adaptive_mesh_drawn(open_viewer):
    scene = floor_scene()
    viewer = open_viewer(scene, SIZE)
    scene.set_adaptive(True)
    scene.lights[0] = dataclasses.replace(TORCH, position=(-1.0, 0.3, 1.5))
    viewer.step()
    viewer.on_char(ord("e"))
    deadline = time.monotonic() + 60
    while viewer.heat_map() is None:
        assert time.monotonic() < deadline, "the background error never arrived"
        viewer.step()
    reading = viewer.heat_map()
    assert reading.mesh is scene.mesh and scene.mesh is viewer.mesh_draw.mesh
    want = gouraud_error(scene.mesh, scene.lights, scene.ambient, viewer.watch.samples)
    np.testing.assert_allclose(reading.error.per_triangle, want.per_triangle, atol=1e-6)
    assert 0 < reading.error.max <= scene.max_error  # the adaptive mesh's guarantee, seen by the watch
