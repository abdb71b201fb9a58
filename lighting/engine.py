"""The stateful, culled, incremental lighting engine (placeholder: being written)."""

from __future__ import annotations


class Lighting:
    pass
