"""A linear model as a plant: python-control system, ZOH-sampled, simulated with ``scipy.signal.sosfilt``
on a parallel (modal) realization."""
from __future__ import annotations

from typing import Sequence

import control
import numpy as np
from scipy import signal

from sysid.plant import InputError


class LinearPlant:
    """Any python-control LTI system behind the :class:`sysid.plant.Plant` interface.

    Each input/output channel is sampled with a zero-order hold at ``dt`` (``control.sample_system``) and
    run as parallel second-order sections whose filter state carries over between :meth:`advance` calls, so the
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
        self._channels = {}
        for o in range(sys.noutputs):
            for i in range(sys.ninputs):
                ch = _channel_sections(sysd[o, i])
                if ch is not None:
                    self._channels[(o, i)] = ch
        self._zi: dict[tuple[int, int], np.ndarray] = {}
        self.reset(1)

    def reset(self, n: int = 1) -> None:
        self.n = int(n)
        self._zi = {key: np.zeros((len(sec), self.n, 2)) for key, (_, sec) in self._channels.items()}

    def advance(self, current_a: np.ndarray, copies: Sequence[int] | None = None) -> np.ndarray:
        u = np.asarray(current_a, dtype=float)
        ids = np.arange(self.n) if copies is None else np.asarray(copies, dtype=int)
        if u.ndim != 3 or u.shape[0] != len(ids) or u.shape[2] != len(self.inputs):
            raise InputError(f"current must be (copies={len(ids)}, steps, inputs={len(self.inputs)}), got {u.shape}")
        y = np.zeros((len(ids), u.shape[1], len(self.outputs)))
        for (o, i), (d, sections) in self._channels.items():
            zi = self._zi[(o, i)]
            y[:, :, o] += d * u[:, :, i]
            for s, sec in enumerate(sections):
                out, zf = signal.sosfilt(sec[None, :], u[:, :, i], axis=1, zi=zi[s:s + 1, ids, :])
                zi[s:s + 1, ids, :] = zf
                y[:, :, o] += out
        return y


def _channel_sections(siso: control.StateSpace) -> tuple[float, np.ndarray] | None:
    """Parallel-form realization ``y = d u + sum_i section_i(u)`` of a discrete SISO system.

    From the eigendecomposition of A: a complex pair of modes (residue r, pole lam) is the real section
    ``(2 Re(r) z^-1 - 2 Re(r conj(lam)) z^-2) / (1 - 2 Re(lam) z^-1 + |lam|^2 z^-2)``, a real mode
    ``r z^-1 / (1 - lam z^-1)``. No polynomial is ever expanded or factored: with poles at 0.9999 (10 kHz
    sampling of a 3 Hz mode) polynomial routes lose the zeros' accuracy. Returns None for a zero system.
    """
    d = float(np.asarray(siso.D).ravel()[0])
    if siso.nstates == 0:
        return None if d == 0 else (d, np.zeros((0, 6)))
    lam, V = np.linalg.eig(np.asarray(siso.A))
    res = (np.asarray(siso.C) @ V).ravel() * np.linalg.solve(V, np.asarray(siso.B)).ravel()
    rows, used = [], np.zeros(len(lam), dtype=bool)
    scale = np.max(np.abs(res)) if len(res) else 0.0
    for i in np.argsort(-lam.imag):
        if used[i] or abs(res[i]) <= 1e-14 * scale:
            used[i] = True
            continue
        used[i] = True
        if lam[i].imag > 1e-12:
            j = np.argmin(np.where(used, np.inf, np.abs(lam - np.conj(lam[i]))))
            used[j] = True
            r, l = res[i], lam[i]
            rows.append([0.0, 2 * r.real, -2 * (r * np.conj(l)).real, 1.0, -2 * l.real, abs(l) ** 2])
        else:
            rows.append([0.0, res[i].real, 0.0, 1.0, -lam[i].real, 0.0])
    if not rows and d == 0:
        return None
    return d, np.array(rows, dtype=float).reshape(-1, 6)
