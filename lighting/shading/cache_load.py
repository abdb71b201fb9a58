"""numba's cached kernels loaded without its compiler's set-up: about 0.18 s off every start.

Before loading machine code from its cache, numba refreshes its target context: it starts
its runtime (which cached code calls to allocate arrays) and imports and registers every
implementation its compiler might need (linear algebra, random generators, typed containers,
...), then refreshes the typing context. Cached code needs only the runtime; the compiler
refreshes everything itself before it compiles (`numba.core.compiler.compile_extra`), so a
kernel that misses the cache still compiles as before.

Loading also rebuilds each compiled function's environment, which names the module of its
source: for numba's own array code (`np.empty`'s and the like, compiled into every kernel that
allocates) that is `numba.np.arrayobj`, whose import pulls in numba's strings, hashing and
random generators (about 40 ms). Compiled code without Python objects reads only an
environment's constants, never the module; a module not imported yet is given as its name alone.

Applied to the numba versions it was checked on; others keep numba's own loading.
"""

from __future__ import annotations

import sys

import numba
from numba.core import caching, environment
from numba.core.runtime import nrt

#: numba versions whose `Cache.load_overload` was read and found to be refresh + `_load_overload`,
#: and whose `environment._rebuild_env` imports the module only to hold its globals.
CHECKED = ((0, 68),)


def _load_overload(self: caching.Cache, sig: object, target_context: object) -> object:
    """numba's `Cache.load_overload` with only the runtime started, not the compiler's registries."""
    nrt.rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def _rebuild_env(modname: str, consts: list, env_name: str) -> environment.Environment:
    """numba's `environment._rebuild_env` without importing the module when it is not imported yet."""
    env = environment.lookup_environment(env_name)
    if env is not None:
        return env
    module = sys.modules.get(modname)
    env = environment.Environment(module.__dict__ if module is not None else {"__name__": modname})
    env.consts[:] = consts
    env.env_name = env_name
    environment.Environment._memo[env_name] = env
    return env


def install() -> bool:
    """Use the lighter loading when this numba is one it was checked on; whether it is used."""
    version = tuple(int(part) for part in numba.__version__.split(".")[:2])
    if version not in CHECKED or not hasattr(caching.Cache, "_load_overload"):
        return False
    caching.Cache.load_overload = _load_overload
    # the cache's pickles name numba's function: unpickling finds this one, and pickling (a kernel
    # compiled and cached) still writes numba's name, so the cache files stay numba's own
    _rebuild_env.__module__, _rebuild_env.__qualname__ = environment.__name__, "_rebuild_env"
    environment._rebuild_env = _rebuild_env
    return True
