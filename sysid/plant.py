"""The plant interface every tool in ``sysid`` talks to: set coil currents, advance time, read sensors.

Implemented by the MuJoCo twin (``twin.plant.TwinPlant``), by any linear model
(:class:`sysid.linear_plant.LinearPlant`) and, by anyone who writes the few lines, by the real testbed.
``sysid`` never imports MuJoCo.

A plant runs ``n`` independent copies side by side (``n <= plant.max_parallel``; hardware has one),
sampled every ``dt`` seconds. Inputs are coil currents [A] held for one sample (zero-order hold);
outputs are the readings after each sample, in SI units, named like the scene's sensors
(``hand_unit_pos_x`` [m], ``hand_unit_acc_x`` [m/s^2], ...).
"""
from __future__ import annotations

from typing import Protocol, Sequence, runtime_checkable

import numpy as np


class InputError(ValueError):
    """Bad user input to a sysid tool (message: one line naming the file or field and what is wrong)."""


@runtime_checkable
class Plant(Protocol):
    """What a sweep, a fit validation or an ILC needs of a plant."""

    #: sample period [s]
    dt: float
    #: names of the coil currents it accepts [A]
    inputs: tuple[str, ...]
    #: names of the readings it returns (SI)
    outputs: tuple[str, ...]
    #: how many copies can run side by side (1 for hardware)
    max_parallel: int
    #: (len(inputs), 2) current limits [A]
    input_limits: np.ndarray

    def reset(self, n: int = 1) -> None:
        """Put ``n`` copies at rest (time 0, zero current)."""

    def advance(self, current_a: np.ndarray, copies: Sequence[int] | None = None) -> np.ndarray:
        """Apply ``current_a`` of shape ``(len(copies), steps, len(inputs))`` and return the readings,
        ``(len(copies), steps, len(outputs))``; ``copies`` None means all."""


def check_plant(plant) -> None:
    """Refuse, in one line, a plant that lacks what :class:`Plant` lists or whose sample period ``dt`` is not a
    finite number > 0 [s]: before any current is set from it."""
    missing = [m for m in ("dt", "inputs", "outputs", "max_parallel", "input_limits", "reset", "advance")
               if not hasattr(plant, m)]
    if missing:
        raise InputError(f"plant {type(plant).__name__} has no {', '.join(missing)}: a plant needs dt, inputs, outputs, "
                         f"max_parallel, input_limits, reset(n) and advance(current) (sysid.plant.Plant)")
    try:
        dt = float(plant.dt)
    except (TypeError, ValueError):
        raise InputError(f"plant dt {plant.dt!r} must be a number [s]") from None
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"plant dt {dt!r} s must be finite and > 0")
    if not (isinstance(plant.max_parallel, (int, np.integer)) and plant.max_parallel >= 1):
        raise InputError(f"plant max_parallel {plant.max_parallel!r} must be a whole number >= 1")


def index_of(names: Sequence[str], wanted: str, what: str) -> int:
    """Position of ``wanted`` in ``names`` or an :class:`InputError` listing what there is."""
    try:
        return list(names).index(wanted)
    except ValueError:
        raise InputError(f"plant has no {what} {wanted!r}; it has {', '.join(names)}") from None


def run_open_loop(plant: Plant, current_a: np.ndarray, inputs: Sequence[str], outputs: Sequence[str]) -> np.ndarray:
    """Run one copy from rest with ``current_a`` ``(steps, len(inputs))`` on the named inputs (others 0).

    Returns
    -------
    ndarray
        ``(steps, len(outputs))`` readings of the named outputs.
    """
    cur = np.asarray(current_a, dtype=float)
    if cur.ndim == 1:
        cur = cur[:, None]
    in_idx = [index_of(plant.inputs, n, "input") for n in inputs]
    out_idx = [index_of(plant.outputs, n, "output") for n in outputs]
    full = np.zeros((1, cur.shape[0], len(plant.inputs)))
    full[0][:, in_idx] = cur
    plant.reset(1)
    return plant.advance(full)[0][:, out_idx]
