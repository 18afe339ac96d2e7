"""Discrete-time LTI filters run one sample at a time, as the FPGA runs them.

A continuous controller is sampled with ``control.sample_system`` (Tustin or ZOH) and stepped as a
preallocated state update ``x <- A x + B e``, ``u = C x + D e``: no allocation per sample.
"""
from __future__ import annotations

import control
import numpy as np


class DiscreteFilter:
    """A SISO continuous transfer function, discretized at ``dt``, stepped sample by sample.

    Parameters
    ----------
    tf : control.TransferFunction or control.StateSpace
        Continuous SISO system (e.g. thesis eq D.1 in SI units).
    dt : float
        Sample period [s].
    method : {"tustin", "zoh"}
    """

    def __init__(self, tf, dt: float, method: str = "tustin"):
        if method not in ("tustin", "zoh"):
            raise ValueError(f"discretization method {method!r} must be tustin or zoh")
        if not dt > 0:
            raise ValueError(f"sample period dt = {dt} s must be > 0")
        sysd = control.sample_system(control.ss(tf), dt, method=method)
        self.discrete = sysd
        self.A = np.asarray(sysd.A, dtype=float)
        self.B = np.asarray(sysd.B, dtype=float).ravel()
        self.C = np.asarray(sysd.C, dtype=float).ravel()
        self.D = float(np.asarray(sysd.D).ravel()[0])
        n = self.A.shape[0]
        # [x; e] and [A B; C D]: one matrix-vector product per sample into preallocated arrays
        self._xe = np.zeros(n + 1)
        self._M = np.block([[self.A, self.B[:, None]], [self.C[None, :], np.array([[self.D]])]])
        self._out = np.zeros(n + 1)

    @property
    def x(self) -> np.ndarray:
        return self._xe[:-1]

    def reset(self) -> None:
        self._xe[:] = 0.0

    def step(self, e: float) -> float:
        """Output for input ``e`` at this sample; advances the state."""
        self._xe[-1] = e
        np.dot(self._M, self._xe, out=self._out)
        self._xe[:-1] = self._out[:-1]
        return float(self._out[-1])
