"""A linear model as a plant: python-control system, ZOH-sampled, simulated with ``scipy.signal.sosfilt``."""
from __future__ import annotations

from typing import Sequence

import control
import numpy as np
from scipy import signal

from sysid.plant import InputError


class LinearPlant:
    """Any python-control LTI system behind the :class:`sysid.plant.Plant` interface.

    Each input/output channel is sampled with a zero-order hold at ``dt`` (``control.sample_system``) and
    run as second-order sections whose filter state carries over between :meth:`advance` calls, so the
    plant behaves like the testbed sampled by its DAQ. Copies are vectorized (``max_parallel`` is large).

    Parameters
    ----------
    sys : control.LTI
        Continuous (or already discrete with ``sys.dt == dt``) system, inputs coil current [A] (or the
        thesis' unstated force units), outputs in SI.
    dt : float
        Sample period [s].
    inputs, outputs : sequence of str
        Names of the system's inputs and outputs, in order.
    input_limits : array-like, optional
        ``(n_in, 2)`` current limits [A]; default unbounded.
    """

    max_parallel = 4096

    def __init__(self, sys: control.LTI, dt: float, inputs: Sequence[str], outputs: Sequence[str],
                 input_limits: np.ndarray | None = None):
        if not dt > 0:
            raise InputError(f"sample period dt = {dt} s must be > 0")
        sys = control.ss(sys)
        if len(inputs) != sys.ninputs or len(outputs) != sys.noutputs:
            raise InputError(f"system has {sys.ninputs} inputs / {sys.noutputs} outputs, "
                             f"names given for {len(inputs)} / {len(outputs)}")
        sysd = sys if sys.isdtime(strict=True) else control.sample_system(sys, dt, method="zoh")
        self.dt = float(dt)
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)
        self.input_limits = (np.tile([-np.inf, np.inf], (len(inputs), 1)) if input_limits is None
                             else np.asarray(input_limits, dtype=float))
        self._sos = {}
        for o in range(sys.noutputs):
            for i in range(sys.ninputs):
                sos = _channel_sos(sysd[o, i])
                if sos is not None:
                    self._sos[(o, i)] = sos
        self._zi: dict[tuple[int, int], np.ndarray] = {}
        self.reset(1)

    def reset(self, n: int = 1) -> None:
        self.n = int(n)
        self._zi = {key: np.zeros((sos.shape[0], self.n, 2)) for key, sos in self._sos.items()}

    def advance(self, current_a: np.ndarray, copies: Sequence[int] | None = None) -> np.ndarray:
        u = np.asarray(current_a, dtype=float)
        ids = np.arange(self.n) if copies is None else np.asarray(copies, dtype=int)
        if u.ndim != 3 or u.shape[0] != len(ids) or u.shape[2] != len(self.inputs):
            raise InputError(f"current must be (copies={len(ids)}, steps, inputs={len(self.inputs)}), got {u.shape}")
        y = np.zeros((len(ids), u.shape[1], len(self.outputs)))
        for (o, i), sos in self._sos.items():
            zi = self._zi[(o, i)]
            out, zf = signal.sosfilt(sos, u[:, :, i], axis=1, zi=zi[:, ids, :])
            zi[:, ids, :] = zf
            y[:, :, o] += out
        return y


def _channel_sos(siso: control.StateSpace) -> np.ndarray | None:
    """Second-order sections of a discrete SISO system, or None if it is identically zero.

    Poles are the eigenvalues of A and zeros those of the Rosenbrock pencil (``control``), not the roots of
    expanded polynomials: with poles at 0.9999 (10 kHz sampling of a 3 Hz mode) the polynomial route of
    ``scipy.signal.ss2zpk`` puts them outside the unit circle.
    """
    d = float(np.asarray(siso.D).ravel()[0])
    if siso.nstates == 0:
        return None if d == 0 else np.array([[d, 0, 0, 1, 0, 0]])
    poles = np.linalg.eigvals(siso.A)
    zeros = np.asarray(siso.zeros())
    zeros = zeros[np.isfinite(zeros)]
    z0 = np.exp(0.05j)  # a point off every pole and zero near z = 1
    h0 = complex((siso.C @ np.linalg.solve(z0 * np.eye(siso.nstates) - siso.A, siso.B) + siso.D).ravel()[0])
    if h0 == 0:
        return None
    k = h0 * np.prod(z0 - poles) / np.prod(z0 - zeros)
    return signal.zpk2sos(zeros, poles, float(np.real(k)))
