"""Hypothesis strategies shared by several test modules."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from app.model.camera import MAX_PITCH, OrbitCamera
from lighting import PointLight

#: The fuzz tests' settings: the same examples on every run (derandomized, no example database), so a
#: failure reproduces anywhere; no deadline and no too-slow check, since a slow example on a loaded
#: machine is not a fault of the code under test.
FUZZ = settings(derandomize=True, database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Coordinates from the ordinary to the absurd: tiny, huge, subnormal, far from the origin.
extreme = st.one_of(
    st.floats(-1e300, 1e300, allow_nan=False),
    st.sampled_from([0.0, 1e-30, -1e-30, 1e20, -1e20, 1e6, 1e6 + 0.01, 5e-324]),
)
#: Normals that are not (nearly) zero: the Mesh normalises them.
normal = st.tuples(*[st.floats(-10, 10)] * 3).filter(lambda v: math.hypot(*v) > 1e-3)
#: Loose vertices (position, normal) at extreme coordinates.
extreme_vertices = st.lists(st.tuples(st.tuples(extreme, extreme, extreme), normal), min_size=1, max_size=12)
#: Lights at extreme positions with extreme radii and colors up to the limit.
extreme_lights = st.lists(
    st.builds(
        PointLight,
        position=st.tuples(extreme, extreme, extreme),
        color=st.tuples(*[st.floats(0, 1e6)] * 3),
        radius=st.one_of(st.floats(1e-300, 1e300), st.sampled_from([1e-30, 1e30, 5e-324, 1.7e308])),
    ),
    max_size=4,
)

_coords = st.floats(-100, 100)
cameras = st.builds(
    OrbitCamera,
    target=st.tuples(_coords, _coords, _coords),
    distance=st.floats(0.1, 100),
    yaw=st.floats(-math.pi, math.pi),
    pitch=st.floats(-MAX_PITCH, MAX_PITCH),
    fov_y=st.floats(20, 90),
    scene_radius=st.floats(0.05, 50),
)
