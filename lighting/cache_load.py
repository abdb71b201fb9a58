"""numba's cached kernels loaded without its compiler's set-up: about 0.14 s off every start.

Before loading machine code from its cache, numba refreshes its target context: it starts
its runtime (which cached code calls to allocate arrays) and imports and registers every
implementation its compiler might need (linear algebra, random generators, typed containers,
...), then refreshes the typing context. Cached code needs only the runtime; the compiler
refreshes everything itself before it compiles (`numba.core.compiler.compile_extra`), so a
kernel that misses the cache still compiles as before. Applied to the numba versions it was
checked on; others keep numba's own loading.
"""

from __future__ import annotations

import numba
from numba.core import caching
from numba.core.runtime import nrt

#: numba versions whose `Cache.load_overload` was read and found to be refresh + `_load_overload`.
CHECKED = ((0, 68),)


def _load_overload(self: caching.Cache, sig: object, target_context: object) -> object:
    """numba's `Cache.load_overload` with only the runtime started, not the compiler's registries."""
    nrt.rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def install() -> bool:
    """Use the lighter loading when this numba is one it was checked on; whether it is used."""
    version = tuple(int(part) for part in numba.__version__.split(".")[:2])
    if version not in CHECKED or not hasattr(caching.Cache, "_load_overload"):
        return False
    caching.Cache.load_overload = _load_overload
    return True
