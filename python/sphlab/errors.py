"""Exceptions raised by sphlab. Every engine failure reaches Python as one of these or as a
ValueError naming the offending parameter."""

from __future__ import annotations


class SceneError(ValueError):
    """A scene is invalid; the message names the field and how to fix it."""


class BlowUpError(RuntimeError):
    """The simulation became unphysical and was stopped at the last good state.

    Attributes: ``time`` (s) and ``step`` at detection, ``particle_id`` of the first offending
    particle, and ``cause`` (the likely reason, with a suggested remedy).
    """

    def __init__(self, message: str, time: float = float("nan"), step: int = -1,
                 particle_id: int = -1, cause: str = "") -> None:
        super().__init__(message)
        self.time = time
        self.step = step
        self.particle_id = particle_id
        self.cause = cause
