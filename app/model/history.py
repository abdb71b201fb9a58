"""Undo and redo of the light and ambient edits: the states before each step, as plain data.

A state is what the lights and ambient were (`LightState`: immutable `PointLight`s and a
color), so undoing is putting an earlier state back. Edits of one gesture (the moves of
one drag, the values of one slider drag, the keys held in one press) make one step: the
scene records the state before an edit only when the step is `sealed`, and the viewer
seals it when no gesture is under way (no drag, no panel item held). No GL, no glfw.
"""

from __future__ import annotations

from dataclasses import dataclass

from lighting.light import PointLight

#: Steps kept for undo: an hour of editing is far below, and each is a few small tuples.
MAX_STEPS = 500


@dataclass(frozen=True)
class LightState:
    """The lights and ambient at one moment; equal states mean nothing to undo between them."""

    lights: tuple[PointLight, ...]
    ambient: tuple[float, float, float]


class History:
    """The undo and redo stacks of `LightState`s (oldest first)."""

    def __init__(self, max_steps: int = MAX_STEPS) -> None:
        if max_steps < 1:
            raise ValueError(f"max_steps: must be >= 1, got {max_steps}")
        self.max_steps = max_steps
        self._undo: list[LightState] = []
        self._redo: list[LightState] = []
        self.sealed = True  # the next edit starts a new step

    def before_edit(self, state: LightState) -> None:
        """Called with the state an edit is about to change: it starts a step when the last one
        is sealed (else the edit joins the step under way). Clears what could be redone."""
        if not self.sealed:
            return
        self.sealed = False
        self._redo.clear()
        if not self._undo or self._undo[-1] != state:
            self._undo.append(state)
            del self._undo[: -self.max_steps]

    def seal(self) -> None:
        """End the step under way: the next edit starts a new one."""
        self.sealed = True

    def undo(self, current: LightState) -> LightState | None:
        """The state before the last step (None: nothing to undo); `current` becomes redoable."""
        self.sealed = True
        while self._undo:
            state = self._undo.pop()
            if state != current:  # a step that changed nothing is skipped
                self._redo.append(current)
                return state
        return None

    def redo(self, current: LightState) -> LightState | None:
        """The state the last undo left (None: nothing to redo); `current` becomes undoable."""
        self.sealed = True
        if not self._redo:
            return None
        self._undo.append(current)
        return self._redo.pop()
