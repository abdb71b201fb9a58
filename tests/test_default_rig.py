"""The rig a model without one gets: the product's red, blue and white lights around it, each
lighting what the first view shows, every marker on screen (issue 10, item 6).

Checked on generated models of the shapes users bring: a closed solid (sphere, cube), a flat
floor, a thin bar, a tall pole and a box open at the front seen from inside (the Cornell box).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import lighting
from app.model.picking import project
from app.model.scene import Scene
from app.ui.controls import Controls
from app.ui.panel import PANEL_WIDTH
from tests.builders import floor_mesh

SIZE = (1280, 720)


def uv_sphere(radius: float = 1.0, center=(0.0, 0.0, 0.0), rings: int = 24, segments: int = 48) -> lighting.Mesh:
    """A closed sphere with outward normals."""
    theta = np.linspace(0, math.pi, rings + 1)
    phi = np.linspace(0, 2 * math.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    normals = np.stack([np.sin(t) * np.cos(p), np.cos(t), np.sin(t) * np.sin(p)], axis=-1).reshape(-1, 3)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(rings), np.arange(segments), indexing="ij"))
    a, b = i * segments + j, i * segments + (j + 1) % segments
    c, d = a + segments, b + segments
    triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([b, d, c], 1)])
    return lighting.Mesh(normals * radius + np.asarray(center), normals, triangles)


def box(lo, hi, inward: bool = False, open_front: bool = False) -> lighting.Mesh:
    """An axis-aligned box of 6 quads (3x3 cells each) with outward normals, or inward ones (a
    room seen from inside), optionally without its +z wall."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    positions, normals, triangles = [], [], []
    for axis in range(3):
        for side, value in ((-1, lo[axis]), (1, hi[axis])):
            if open_front and axis == 2 and side == 1:
                continue
            u, v = [k for k in range(3) if k != axis]
            s = np.linspace(0, 1, 4)
            gu, gv = np.meshgrid(s, s, indexing="ij")
            p = np.zeros((16, 3))
            p[:, axis] = value
            p[:, u] = lo[u] + gu.ravel() * (hi[u] - lo[u])
            p[:, v] = lo[v] + gv.ravel() * (hi[v] - lo[v])
            n = np.zeros(3)
            n[axis] = -side if inward else side
            base = sum(len(q) for q in positions)
            for gi in range(3):
                for gj in range(3):
                    q = [
                        base + gi * 4 + gj,
                        base + (gi + 1) * 4 + gj,
                        base + (gi + 1) * 4 + gj + 1,
                        base + gi * 4 + gj + 1,
                    ]
                    tris = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
                    # counter-clockwise seen from where the normal points
                    e1, e2 = p[q[1] - base] - p[q[0] - base], p[q[2] - base] - p[q[0] - base]
                    if np.cross(e1, e2) @ n < 0:
                        tris = [t[::-1] for t in tris]
                    triangles += tris
            positions.append(p)
            normals.append(np.tile(n, (16, 1)))
    return lighting.Mesh(np.concatenate(positions), np.concatenate(normals), np.array(triangles))


MODELS = {
    "sphere": lambda: uv_sphere(0.05, (0.01, 0.1, -0.02)),  # small, off the origin, as scans often are
    "cube": lambda: box((-1, -1, -1), (1, 1, 1)),
    "floor": lambda: floor_mesh(cells=8, size=40.0),
    "bar": lambda: box((-5, -0.1, -0.1), (5, 0.1, 0.1)),
    "pole": lambda: box((-0.1, 0, -0.1), (0.1, 8, 0.1)),
    "open room": lambda: box((-1, 0, -1), (1, 2, 1), inward=True, open_front=True),
}


def first_view(mesh: lighting.Mesh) -> Scene:
    """The scene as the viewer first shows it: default rig, framed beside the panel."""
    scene = Scene(mesh, aspect=SIZE[0] / SIZE[1])
    controls = Controls(scene)
    controls.window_size = SIZE
    controls.panel_margin = PANEL_WIDTH + 10
    controls.frame_scene(home=True)
    return scene


@pytest.mark.parametrize("name", list(MODELS))
def test_a_model_without_a_rig_gets_red_blue_and_white_lights_with_every_marker_beside_the_panel(name):
    scene = first_view(MODELS[name]())
    assert [light.name for light in scene.lights] == ["red", "blue", "white"]
    colors = [light.color for light in scene.lights]
    assert colors[0][0] > max(colors[0][1:]) and colors[1][2] > max(colors[1][:2]) and min(colors[2]) == 1.0
    for light in scene.lights:
        at = project(scene.camera, np.array(light.position), *SIZE)
        assert at is not None, light.name
        assert PANEL_WIDTH + 20 <= at[0] <= SIZE[0] - 10 and 10 <= at[1] <= SIZE[1] - 10, (light.name, at)
        assert light.radius == pytest.approx(2 * scene.size)


@pytest.mark.parametrize("name", list(MODELS))
def test_each_default_light_lights_a_good_part_of_what_the_first_view_shows(name):
    scene = first_view(MODELS[name]())
    mesh, camera = scene.mesh, scene.camera
    eye = camera.eye()
    xy = np.array([project(camera, p, *SIZE) or (-1, -1, 0) for p in mesh.positions])[:, :2]
    on_screen = (xy[:, 0] >= 0) & (xy[:, 0] <= SIZE[0]) & (xy[:, 1] >= 0) & (xy[:, 1] <= SIZE[1])
    seen = on_screen & (np.einsum("ij,ij->i", mesh.normals, eye - mesh.positions) > 0)
    assert seen.sum() > 20
    for light in scene.lights:
        gain = lighting.shade(mesh, [light], (0, 0, 0)).max(axis=1) / max(light.color)
        # a point light beside a cube reaches one or two of the three faces seen; real models
        # (bunny, teapot, spot, ogre, suzanne, Cornell box) get 30-80% of what is seen lit
        assert (gain[seen] > 0.1).mean() > 0.15, light.name


def test_a_default_light_stands_outside_a_solid_model():
    scene = first_view(MODELS["cube"]())
    for light in scene.lights:
        assert np.abs(light.position).max() > 1.0, light.name


def test_the_first_view_looks_at_the_largest_visible_side_and_keeps_plus_z_when_no_side_is_larger():
    from app.model.camera import DEFAULT_YAW

    long_along_z = box((-0.5, 0.0, -2.0), (0.5, 1.0, 2.0))  # a cow facing -z: its tail would face the +z view
    scene = Scene(long_along_z, aspect=SIZE[0] / SIZE[1])
    assert scene.camera.yaw == pytest.approx(math.pi / 2 + DEFAULT_YAW)
    assert scene.camera.eye()[0] > 0 and abs(scene.camera.eye()[0]) > abs(scene.camera.eye()[2])  # its flank
    for name in ("bar", "open room", "cube"):
        assert Scene(MODELS[name](), aspect=SIZE[0] / SIZE[1]).camera.yaw == pytest.approx(DEFAULT_YAW), name
