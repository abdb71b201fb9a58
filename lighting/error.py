"""Vertex lighting against exact per-point lighting (placeholder: being written)."""

from __future__ import annotations


def gouraud_error(mesh, lights, ambient, samples: int = 16):
    raise NotImplementedError
