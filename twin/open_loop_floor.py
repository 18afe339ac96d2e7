"""How far an open loop's peaks move under nudges that no controller can avoid.

A controller's harm is judged as its peak against the open loop's on the same input. That comparison has a
resolution: any loop puts some small current on its control VCAs, and where the plant is chaotic (the FOUP
knocking on its clamp's ends under slow forcing) a current far too small to do anything else moves the peaks on
its own. :class:`OpenLoopFloor` plays the open loop with a few seeded white currents of :data:`NUDGE_RMS_A` on
the control VCAs (the magnets otherwise at rest on their bearings), the copies stepped together
(:class:`twin.plant.TwinPlant`: a ``mujoco.batch`` for two or more), and reports how far each peak moved, either
way and upwards: a change of peak within that says nothing about the controller.
"""
from __future__ import annotations

import mujoco
import numpy as np

from twin import names
from twin.errors import InputError
from twin.physics import Physics
from twin.plant import TwinPlant

#: RMS of each nudge's white current on every control VCA [A]: what a loop adds by merely being there (one
#: 1.25 um encoder count through the twin PID's hand-unit gain, 2400 A/m, is 3 mA), far below what a controller
#: does (hundreds of mA)
NUDGE_RMS_A = 1e-3
#: nudges per input (seeds 0 .. N-1)
NUDGES = 4


class OpenLoopFloor:
    """The open loop of ``model`` nudged ``nudges`` times per input (see the module docstring).

    Parameters
    ----------
    model : mujoco.MjModel
        The scene as the study runs it (friction as configured there).
    axes : str
        Driven axes, as the disturbance current's columns.
    nudges : int
        Nudged copies per input, >= 1; copy ``j`` draws its current from seed ``j`` (same input, same floor).
    rms_a : float
        RMS of each nudge's current [A], >= 0 (0: every copy is the open loop itself, bit for bit).
    """

    def __init__(self, model: mujoco.MjModel, axes: str, nudges: int = NUDGES, rms_a: float = NUDGE_RMS_A):
        if int(nudges) != nudges or nudges < 1:
            raise InputError(f"nudges {nudges!r} must be a whole number >= 1")
        if not (np.isfinite(rms_a) and rms_a >= 0):
            raise InputError(f"nudge RMS {rms_a!r} A must be finite and >= 0")
        self.axes, self.nudges, self.rms_a = axes, int(nudges), float(rms_a)
        physics = Physics.from_model(model)
        physics.reset_to_home()
        # per signal: the plant's reading and its value at rest, which the open loop's logs
        # (twin.closed_loop.run) are relative to
        read = {f"hand_unit_{a}": (names.hand_unit_pos(a), physics.hand_unit_position(a)) for a in axes}
        if physics.has_foup:
            read.update({f"foup_acc_{a}": (names.reading(names.FOUP_ACC, a), physics.foup_acceleration(a))
                         for a in axes})
        self._signals = list(read)
        self._rest = np.array([rest for _, rest in read.values()])
        inputs = [names.disturbance(a) for a in axes] + [names.control(a) for a in axes]
        self._plant = TwinPlant(model, inputs=inputs, outputs=[reading for reading, _ in read.values()])

    @property
    def signals(self) -> list[str]:
        """The contract signals whose peaks are nudged: ``hand_unit_<axis>`` [m], ``foup_acc_<axis>`` [m/s^2]."""
        return list(self._signals)

    def nudged_peaks(self, disturbance_a: np.ndarray) -> np.ndarray:
        """Peak of every signal of :attr:`signals` per nudged copy, (nudges, signals), for the actuation-VCA
        current ``disturbance_a`` (n, axes) [A], from ``home`` as :func:`twin.closed_loop.run` starts."""
        dist = np.asarray(disturbance_a, dtype=float)
        k = len(self.axes)
        if dist.ndim != 2 or dist.shape[1] != k:
            raise InputError(f"disturbance current must be (samples, {k}), got {dist.shape}")
        u = np.empty((self.nudges, len(dist), 2 * k))
        u[:, :, :k] = dist
        for j in range(self.nudges):
            u[j, :, k:] = self.rms_a * np.random.default_rng(j).standard_normal((len(dist), k))
        self._plant.reset(self.nudges)
        y = self._plant.advance(u)
        return np.max(np.abs(y - self._rest), axis=1)

    def floor(self, open_peaks: dict, disturbance_a: np.ndarray) -> dict:
        """The floor of one input beside its open loop's :func:`twin.metrics.peaks` ``open_peaks``.

        Returns
        -------
        dict
            Per signal of :attr:`signals`: ``floor``, the largest ``|nudged / open - 1|`` (how far a nudge moves
            the peak either way); ``floor_up``, the largest ``nudged / open - 1``, at least 0 (how far it raises
            it); ``nudged_max``, the largest nudged peak (the signal's unit: m or m/s^2).
        """
        got = self.nudged_peaks(disturbance_a)
        base = np.array([open_peaks[s] for s in self._signals])
        change = got / base - 1.0
        per = lambda v: dict(zip(self._signals, v.tolist()))  # noqa: E731
        return {"floor": per(np.max(np.abs(change), axis=0)), "floor_up": per(np.maximum(change.max(axis=0), 0.0)),
                "nudged_max": per(np.max(got, axis=0))}
