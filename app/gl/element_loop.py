"""glArrayElement for every corner from a compiled loop: immediate mode's per-vertex calls without a
Python-to-C call each.

The "compiled" stream of `app.gl.render_immediate` sends what "elements" sends, glArrayElement(i)
per corner between glBegin and glEnd with the client arrays set, but its loop over the corners is
machine code (numba) calling the driver's entry point by its address: ~35 ns a corner here instead
of ~140 ns through ctypes. Its machine code is cached on disk as the lighting kernels' is; this
module imports numba, so it is imported when the stream is first drawn.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def _call_void_int(typingctx, address, value):
    """f(value) for the C function void f(int) at `address` (an integer)."""

    def codegen(context, builder, signature, args):
        function_type = ir.FunctionType(ir.VoidType(), [ir.IntType(32)])
        function = builder.inttoptr(args[0], function_type.as_pointer())
        builder.call(function, [builder.trunc(args[1], ir.IntType(32))])
        return context.get_dummy_value()

    return types.void(types.intp, types.int64), codegen


@numba.njit(cache=True)
def _each_corner(address: int, corners: np.ndarray) -> None:
    for corner in corners:
        _call_void_int(address, corner)


#: The one signature the stream calls it with: an entry point's address, the int64 corner ids.
SIGNATURE = (types.int64, types.int64[::1])


def compile_ahead() -> None:
    """Compile (and cache) the loop for `SIGNATURE` without calling it: no GL context needed."""
    _each_corner.compile(SIGNATURE)


def array_elements(address: int, corners: np.ndarray) -> None:
    """Call glArrayElement (its entry point at `address`) once for each of the int64 `corners`, in order."""
    _each_corner(address, corners)
