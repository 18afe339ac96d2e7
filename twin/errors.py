"""The errors the twin raises on purpose, in one place; each message is one line naming what was wrong.

``InputError`` is the plant interface's own (:mod:`sysid.plant`, which cannot import the twin) and is the
base of every refusal of bad input; the twin adds the scene, the output folder and a run that diverged.
The command line turns each of them into one line on stderr and exit code 2 (:func:`twin.cli.guarded`).
"""
from __future__ import annotations

from sysid.plant import InputError

__all__ = ["InputError", "SceneError", "OutputError", "DivergenceError", "ControllerFailure"]


class SceneError(ValueError):
    """A scene name, file or parameter that cannot be used (names the file and the value)."""


class OutputError(ValueError):
    """An output folder that cannot be created or written."""


class DivergenceError(FloatingPointError):
    """A simulation that blew up: a MuJoCo warning, a non-finite reading or a runaway amplitude (says when
    and which signal).

    ``sample`` is the index of the sample at which it was found, where the raiser knows it (else None).
    """

    def __init__(self, message: str, *, sample: int | None = None):
        super().__init__(message)
        self.sample = sample


class ControllerFailure(DivergenceError):
    """A controller's own ``step`` raised during a run (says which exception and when; the original is its
    ``__cause__``). A :class:`DivergenceError`, so a study that judges many runs records it for that run as it
    records a loop that diverged, and goes on with the others."""
