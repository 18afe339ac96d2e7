"""A linear model as a plant: python-control system, ZOH-sampled, run in its modal (diagonal) form."""
from __future__ import annotations

from typing import Sequence

import control
import numpy as np
from scipy import signal

from sysid.plant import InputError

#: below this many samples per call, step the modal state directly (closed loops advance one sample)
_SHORT = 32


class LinearPlant:
    """Any python-control LTI system behind the :class:`sysid.plant.Plant` interface.

    The system is sampled with a zero-order hold at ``dt`` (``control.sample_system``) and diagonalized
    once, ``x_m[k+1] = lam * x_m[k] + B_m u[k]``, ``y = Re(C_m x_m) + D u``: each mode is a first-order
    recursion, run by ``scipy.signal.lfilter`` over long inputs and stepped directly over short ones, with
    the modal state carried between :meth:`advance` calls. No polynomial is expanded or factored: with
    poles at 0.9999 (10 kHz sampling of a 3 Hz mode) polynomial routes lose the zeros' accuracy (eq 3.13
    came back 0.6 % off that way). Copies are vectorized (``max_parallel`` is large).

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
        A = np.asarray(sysd.A, dtype=float)
        self.D = np.asarray(sysd.D, dtype=float).reshape(len(outputs), len(inputs))
        if A.size:
            lam, V = np.linalg.eig(A)
            lam, V = lam.astype(complex), V.astype(complex)  # real modes too: the modal state is complex
            if np.linalg.cond(V) > 1e10:
                raise InputError("linear plant is not diagonalizable (repeated modes, e.g. a free mass's 1/s^2 or two "
                                 "identical modes): it runs modally only; give the free mass a weak spring or the "
                                 "twin modes slightly different frequencies")
            self.lam = lam
            self.Bm = np.linalg.solve(V, np.asarray(sysd.B, dtype=float))  # (modes, inputs)
            self.Cm = np.asarray(sysd.C, dtype=float) @ V  # (outputs, modes)
        else:
            self.lam = np.zeros(0, dtype=complex)
            self.Bm = np.zeros((0, len(inputs)), dtype=complex)
            self.Cm = np.zeros((len(outputs), 0), dtype=complex)
        self.reset(1)

    def reset(self, n: int = 1) -> None:
        self.n = int(n)
        self.x = np.zeros((self.n, len(self.lam)), dtype=complex)

    def advance(self, current_a: np.ndarray, copies: Sequence[int] | None = None) -> np.ndarray:
        u = np.asarray(current_a, dtype=float)
        ids = slice(None) if copies is None else np.asarray(copies, dtype=int)
        n_ids = self.n if copies is None else len(ids)
        if u.ndim != 3 or u.shape[0] != n_ids or u.shape[2] != len(self.inputs):
            raise InputError(f"current must be (copies={n_ids}, steps, inputs={len(self.inputs)}), got {u.shape}")
        steps = u.shape[1]
        x = self.x[ids]
        y = u @ self.D.T
        if steps <= _SHORT:
            for k in range(steps):
                y[:, k] += (x @ self.Cm.T).real
                x = x * self.lam + u[:, k] @ self.Bm.T
        else:
            w = u @ self.Bm.T  # (copies, steps, modes): the input as each mode sees it
            xs = np.empty_like(w)
            for m, lam in enumerate(self.lam):
                # s[k] = x[k+1] = lam s[k-1] + w[k], s[-1] = x[0]
                s, _ = signal.lfilter([1.0], [1.0, -lam], w[:, :, m], axis=1, zi=(lam * x[:, m])[:, None])
                xs[:, 0, m] = x[:, m]
                xs[:, 1:, m] = s[:, :-1]
                x[:, m] = s[:, -1]
            y += (xs @ self.Cm.T).real
        self.x[ids] = x
        return y
