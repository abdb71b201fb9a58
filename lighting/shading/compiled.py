"""`kernels`: the compiled kernels (`lighting.shading.kernels`), imported on first use.

numba's import and the loading of the kernels' cached machine code take about half a
second; importing `lighting` need not: a program pays for them when it first shades
(`vertexlight --help`, a mesh loaded and saved, `vertexlight report --no-gl` before its
first measure do not wait for them).
"""

from __future__ import annotations

import importlib
from types import ModuleType


class _OnFirstUse:
    """Stands for `lighting.shading.kernels`: the first attribute read imports it, and each name read
    is kept on this object, so later reads are plain attribute lookups."""

    def __getattr__(self, name: str) -> object:
        module: ModuleType = importlib.import_module(".kernels", __package__)
        value = getattr(module, name)
        setattr(self, name, value)
        return value


kernels = _OnFirstUse()
