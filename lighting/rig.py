"""Light rigs as JSON (placeholder: being written)."""

from __future__ import annotations


class RigError(ValueError):
    """A malformed light-rig file; the message names the file and the field."""
