"""The shading frame: a mesh's positions as small float32 offsets from a float64 origin.

Part of the data model beside `mesh`: shading, the error metric, picking and the GL renderers all
read a mesh through it (`Mesh.frame`, made once per mesh by `Mesh.derived`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .mesh import Mesh


def readonly(a: np.ndarray) -> np.ndarray:
    """`a`, frozen: the data model's arrays are read-only."""
    a.setflags(write=False)
    return a


class ShadingFrame:
    """Positions as small float32 offsets from a float64 origin, in units of `scale`.

    float32 cannot hold a feature of 0.01 at 1e6 (its step there is 0.06), nor
    square a coordinate of 1e20; offsets from the box centre, divided by a power
    of two close to the box size, stay within [-1, 1] and keep full precision
    (within [-2, 2] for half sizes above 2**1023, whose next power of two is
    not a float). Arrays are structure-of-arrays (x, y, z separate) for
    contiguous ufuncs. `areas` are the triangle areas over 2**area_exponent, the
    power of two that puts the largest in [0.5, 1): the ratios of world areas at
    full precision for every triangle down to 2**-1022 of the largest, at any scale
    and spread (scale**2 units would not: a unit triangle beside a stray vertex at
    1e160 would weigh a subnormal).
    """

    def __init__(self, mesh: Mesh) -> None:
        lo, hi = mesh.bounds
        #: the box rescaled exactly by a power of two to coordinates under 1, so that halving is exact
        #: (it is not for subnormals) and no difference overflows
        shift = -math.frexp(float(np.max(np.abs(mesh.bounds))))[1]
        lo_s, hi_s = np.ldexp(lo, shift), np.ldexp(hi, shift)
        self.origin = np.ldexp(lo_s / 2 + hi_s / 2, -shift)
        extent = float(np.max(hi_s / 2 - lo_s / 2))
        #: scale = 2**ceil(log2(extent)) by frexp (extent = f * 2**e, 0.5 <= f < 1), within the powers of two
        #: a float holds, 2**-1074 to 2**1023
        fraction, exponent = math.frexp(extent)
        self.scale_exponent = min(max(exponent - (fraction == 0.5) - shift, -1074), 1023) if extent > 0 else 0
        self.scale = math.ldexp(1.0, self.scale_exponent)
        with np.errstate(over="ignore"):  # the origin in these units, for `to_local` (inf when absurdly far)
            self.origin_local = readonly(np.ldexp(self.origin, -self.scale_exponent))
        local64 = self.to_local(mesh.positions)
        self.local64 = readonly(local64)
        self.x, self.y, self.z = (readonly(np.ascontiguousarray(local64[:, k], dtype=np.float32)) for k in range(3))
        self.nx, self.ny, self.nz = (
            readonly(np.ascontiguousarray(mesh.normals[:, k], dtype=np.float32)) for k in range(3)
        )
        self.half_extent = readonly(np.ldexp(hi_s / 2 - lo_s / 2, -shift - self.scale_exponent))
        mantissa, exponent = mesh.area_parts
        largest = (np.frexp(mantissa)[1] + exponent)[mantissa > 0]  # each area is under 2**largest
        #: the largest area's own exponent, not at least 0: a mesh of size 1e-170 has areas of 1e-340
        self.area_exponent = int(largest.max()) if len(largest) else 0
        self.areas = readonly(np.ldexp(mantissa, exponent - self.area_exponent))

    def to_local(self, point: np.ndarray) -> np.ndarray:
        """World points (..., 3) in this frame's units (float64): point * 2**-scale_exponent - origin_local,
        the one formula for vertices and lights alike (the drag kernel's `kernels._frame_units` too), so a
        light placed exactly on a vertex lands on it bit for bit; inf where a point lies absurdly far away.
        Both operations are exact or correctly rounded, so numpy's and the kernel's results are the same bits."""
        points = np.asarray(point, dtype=np.float64)
        with np.errstate(over="ignore", under="ignore", invalid="ignore"):
            local = np.ldexp(points, -self.scale_exponent)
            return np.subtract(local, self.origin_local, out=local)  # in place: one array for a mesh's millions
