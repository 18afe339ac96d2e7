"""Discrete-time LTI filters run one sample at a time, as the FPGA runs them.

A continuous controller is sampled with ``control.sample_system`` (Tustin or ZOH) and stepped as a
preallocated state update ``x <- A x + B e``, ``u = C x + D e`` (:class:`DiscreteFilter`); second-order
sections run on a batch of channels at once (:class:`SOSBank`). No allocation per sample.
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


class SOSBank:
    """Second-order sections run on a (batch, channels) state, transposed direct form II, no allocation."""

    def __init__(self, sos: np.ndarray):
        self.sos = np.atleast_2d(np.asarray(sos, dtype=float))
        self.z = np.zeros((0, 0, 0, 2))

    def reset(self, batch: int, channels: int) -> None:
        self.z = np.zeros((len(self.sos), batch, channels, 2))
        self._y = np.zeros((batch, channels))
        self._x = np.zeros((batch, channels))

    def step(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample ``x`` (batch, channels); returns the output (a view, valid until next call)."""
        xin, y = self._x, self._y
        xin[...] = x
        for s, (b0, b1, b2, _, a1, a2) in enumerate(self.sos):
            z = self.z[s]
            np.multiply(b0, xin, out=y)
            y += z[..., 0]
            z[..., 0] = b1 * xin - a1 * y + z[..., 1]
            z[..., 1] = b2 * xin - a2 * y
            xin[...] = y
        return y
