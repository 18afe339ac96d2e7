"""DOBC with a shaped cancellation: the observer's disturbance estimate goes through a causal filter before
the actuator is asked to cancel it.

The thesis' DOBC (and :func:`twin.design.tuning.twin_dobc`) asks the actuator for a fixed share of the estimated
disturbance force (the observer's free gain). With the thesis' +-11.2 mm stroke that cannot be the whole
force: cancelling it below ~5 Hz costs more stroke than the magnet has (``F / (m w^2)``), so a fixed share is
a compromise between the bands where the FOUP's 4.6 Hz clamp mode makes the hand unit's motion costly and
the bands where cancelling costs stroke. :class:`CancellationFilter` replaces the share with a causal filter

    W(z) = theta_0 + sum_j theta_j L_j(z)

over discrete Laguerre networks ``L_j`` (orthonormal, complete for stable causal filters; one network per
pole), with its own ``theta`` per axis. The coefficients are chosen by a linear program on the twin
(:mod:`twin.design.shaping`) -- the best filter of the family for the FOUP peak within the stroke and current
limits on the training references. The magnet's damped PD centring, the double-PI structure and the
stroke governor are the DOBC's (:class:`controllers.dobc.DOBC`).
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from scipy.linalg import block_diag
from scipy.signal import lfilter

from controllers.dobc import DOBC


def laguerre_network(n: int, pole: float) -> tuple[np.ndarray, np.ndarray]:
    """``n`` discrete Laguerre states ``l[k+1] = A l[k] + b u[k]`` with ``pole`` in (0, 1):
    ``L_0(z) = sqrt(1 - a^2) / (z - a)``, ``L_j = L_{j-1} (1 - a z) / (z - a)`` (orthonormal impulse
    responses)."""
    if n < 1 or not 0 < pole < 1:
        raise ValueError(f"a Laguerre network needs n >= 1 states and a pole in (0, 1), got {n}, {pole}")
    A, b = np.zeros((n, n)), np.zeros(n)
    A[0, 0], b[0] = pole, np.sqrt(1.0 - pole * pole)
    for j in range(1, n):
        # l_j[k+1] = a l_j[k] + l_{j-1}[k] - a l_{j-1}[k+1], with l_{j-1}[k+1] = A[j-1] l + b[j-1] u
        A[j] = -pole * A[j - 1]
        A[j, j] += pole
        A[j, j - 1] += 1.0
        b[j] = -pole * b[j - 1]
    return A, b


@dataclass(frozen=True)
class CancellationFilter:
    """``W(z) = theta[:, 0] + theta[:, 1:] . l`` per axis, ``l`` the states of Laguerre networks with poles
    at ``pole_hz`` [Hz] (``sizes`` states each), sampled at ``dt_s`` [s]. ``theta`` is dimensionless (share
    of the estimated force cancelled), one row per axis."""

    theta: np.ndarray
    pole_hz: tuple[float, ...]
    sizes: tuple[int, ...]
    dt_s: float

    def __post_init__(self) -> None:
        theta = np.atleast_2d(np.asarray(self.theta, dtype=float))
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "pole_hz", tuple(float(f) for f in self.pole_hz))
        object.__setattr__(self, "sizes", tuple(int(n) for n in self.sizes))
        if not (np.isfinite(self.dt_s) and self.dt_s > 0):
            raise ValueError(f"cancellation filter dt_s = {self.dt_s!r} must be > 0")
        if len(self.pole_hz) != len(self.sizes) or not self.sizes or min(self.sizes) < 1:
            raise ValueError(f"cancellation filter needs one size >= 1 per pole, got poles {self.pole_hz} sizes "
                             f"{self.sizes}")
        if not all(0 < f < 0.5 / self.dt_s for f in self.pole_hz):
            raise ValueError(f"cancellation filter poles {self.pole_hz} Hz must lie in (0, Nyquist)")
        if theta.shape[1] != self.n_coefficients or not np.all(np.isfinite(theta)):
            raise ValueError(f"cancellation filter theta has shape {theta.shape}, needs (axes, {self.n_coefficients}) "
                             "finite values")

    @property
    def n_states(self) -> int:
        return int(sum(self.sizes))

    @property
    def n_coefficients(self) -> int:
        return 1 + self.n_states

    @property
    def n_axes(self) -> int:
        return int(self.theta.shape[0])

    def poles(self) -> list[float]:
        """The networks' discrete poles ``exp(-2 pi f dt)``."""
        return [float(np.exp(-2 * np.pi * f * self.dt_s)) for f in self.pole_hz]

    def network(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of all networks stacked (block diagonal)."""
        parts = [laguerre_network(n, a) for n, a in zip(self.sizes, self.poles())]
        return block_diag(*[p[0] for p in parts]), np.concatenate([p[1] for p in parts])

    def basis_signals(self, u: np.ndarray) -> np.ndarray:
        """``(n, 1 + n_states)``: the input itself and every network state for input ``u`` (n,) from rest --
        the columns the filter's output is a combination of (row k: the state at k, inputs up to k - 1)."""
        u = np.asarray(u, dtype=float)
        cols = [u]
        for n, a in zip(self.sizes, self.poles()):
            x = lfilter([0.0, np.sqrt(1.0 - a * a)], [1.0, -a], u)
            cols.append(x)
            for _ in range(n - 1):
                x = lfilter([-a, 1.0], [1.0, -a], x)
                cols.append(x)
        return np.column_stack(cols)

    def frequency_response(self, f_hz: np.ndarray) -> np.ndarray:
        """``(n_axes, len(f_hz))`` complex ``W(e^{j w dt})``."""
        A, b = self.network()
        z = np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * self.dt_s)
        eye = np.eye(len(b))
        states = np.stack([np.linalg.solve(zk * eye - A, b) for zk in z])  # (nf, n_states)
        return self.theta[:, :1] + self.theta[:, 1:] @ states.T

    def to_dict(self) -> dict:
        return {"theta": self.theta.tolist(), "pole_hz": list(self.pole_hz), "sizes": list(self.sizes),
                "dt_s": self.dt_s}

    @classmethod
    def from_dict(cls, d: dict) -> "CancellationFilter":
        missing = {"theta", "pole_hz", "sizes", "dt_s"} - set(d)
        if missing:
            raise ValueError(f"cancellation filter lacks {', '.join(sorted(missing))}")
        return cls(np.asarray(d["theta"], dtype=float), tuple(d["pole_hz"]), tuple(d["sizes"]), float(d["dt_s"]))


class ShapedDOBC(DOBC):
    """:class:`controllers.dobc.DOBC` whose cancellation is ``W(z)`` of a :class:`CancellationFilter`
    applied to the observer's disturbance estimate (give the observer at gain 1: the filter carries the
    share). Everything else -- Q-filtered previous effort, double PI, stroke governor, authority gain,
    saturation -- is the DOBC's. :meth:`record` keeps the disturbance estimate of a run (what
    :mod:`twin.design.shaping` trains on).
    """

    def __init__(self, dt: float, observer_sos: np.ndarray, shaping: CancellationFilter, n_axes: int = 1, **kw):
        if shaping.n_axes != n_axes:
            raise ValueError(f"cancellation filter has {shaping.n_axes} axes, the controller {n_axes}")
        if abs(shaping.dt_s - dt) > 1e-12 * dt:
            raise ValueError(f"cancellation filter was built for dt = {shaping.dt_s} s, the controller runs at {dt} s")
        if kw.get("q_sos") is None:
            raise ValueError("ShapedDOBC needs the observer's Q (q_sos): its estimate must be the disturbance alone")
        self.shaping = shaping
        A, b = shaping.network()
        self._AT, self._b = A.T.copy(), b
        self._theta0 = shaping.theta[:, 0].copy()
        self._theta = shaping.theta[:, 1:].copy()
        self.disturbance_log = None
        super().__init__(dt, observer_sos, n_axes, **kw)

    def record(self, n: int) -> None:
        """Keep the disturbance estimate [N] of the next ``n`` steps (batch 0) in :attr:`disturbance_log`."""
        self.disturbance_log = np.zeros((int(n), self.n_axes))

    def reset(self, batch: int = 1) -> None:
        super().reset(batch)
        self.lag = np.zeros((batch, self.n_axes, len(self._b)))
        self._next = np.zeros_like(self.lag)
        self._ff = np.zeros((batch, self.n_axes))
        self._k = 0

    def _state(self) -> list[np.ndarray]:
        return super()._state() + [self.lag]

    def _law(self, x_hu: np.ndarray, x_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        total = self.observer.step(x_hu)
        d = total - self.q.step(self.prev_force)
        log = self.disturbance_log
        if log is not None and self._k < len(log):
            log[self._k] = d[0]
        self._k += 1
        th0, th = self._theta0[:self.n_axes], self._theta[:self.n_axes]
        np.einsum("ban,an->ba", self.lag, th, out=self._ff)
        self._ff += th0 * d
        np.matmul(self.lag, self._AT, out=self._next)
        self._next += self._b * d[..., None]
        self.lag[...] = self._next
        hu, mm = self.pi_parts(x_hu, x_mm)
        return -self._ff / self.hu_force_per_amp + hu, mm

    def axis(self, i: int) -> "ShapedDOBC":
        """A one-axis copy carrying axis ``i``'s filter (for :func:`controllers.dobc.state_space`, which reads
        off axis 0)."""
        c = copy.deepcopy(self)
        c.n_axes = 1
        c._theta0, c._theta = self._theta0[i:i + 1].copy(), self._theta[i:i + 1].copy()
        c.reset(1)
        return c
