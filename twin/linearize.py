"""Small-signal linearization of a scene around ``home`` with MuJoCo's own finite differences.

``mujoco.mjd_transitionFD`` gives the discrete-time state space (one ``timestep``) of
``x = [dq, qvel, act]`` with inputs ``ctrl`` and outputs ``sensordata``.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from twin.scenes import home_qpos


@dataclass(frozen=True)
class Linearization:
    """Discrete-time state space ``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u[k]``.

    ``u`` are actuator controls (coil current [A]), ``y`` the sensor data (SI), ``dt`` [s].
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    actuators: tuple[str, ...]
    sensor_rows: dict[str, slice]

    def siso(self, actuator: str, sensor: str, component: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, b, c, d)`` of one input/output pair."""
        if actuator not in self.actuators:
            raise KeyError(f"no actuator {actuator!r}; have {', '.join(self.actuators)}")
        if sensor not in self.sensor_rows:
            raise KeyError(f"no sensor {sensor!r}; have {', '.join(self.sensor_rows)}")
        i = self.actuators.index(actuator)
        row = self.sensor_rows[sensor].start + component
        return self.A, self.B[:, [i]], self.C[[row], :], self.D[[row]][:, [i]]

    def frequency_response(self, actuator: str, sensor: str, f_hz: np.ndarray, component: int = 0) -> np.ndarray:
        """Complex response [sensor unit / A] at ``f_hz`` [Hz] of the discrete system (z = e^{j w dt})."""
        A, b, c, d = self.siso(actuator, sensor, component)
        return self._response(b, c, d, f_hz)

    def response_matrix(self, actuators: list[str], sensor: str, components: list[int],
                        f_hz: np.ndarray) -> np.ndarray:
        """``(len(f_hz), len(components), len(actuators))`` complex responses [sensor unit / A]: component
        ``components[i]`` of ``sensor`` per ``actuators[j]`` at ``f_hz`` [Hz], as :meth:`frequency_response`
        gives them one by one, from one diagonalization and one resolvent for all pairs."""
        for a in actuators:
            self.siso(a, sensor)  # the names checked, as one pair at a time would
        cols = [self.actuators.index(a) for a in actuators]
        rows = [self.sensor_rows[sensor].start + c for c in components]
        lam, V, z = self._modes(f_hz)
        gain = (self.C[rows] @ V)[:, :, None] * np.linalg.solve(V, self.B[:, cols])[None, :, :]  # (out, state, in)
        resolvent = 1.0 / (z[:, None] - lam[None, :])  # (f, state): the costly part, shared by every pair
        h = resolvent @ gain.transpose(1, 0, 2).reshape(len(lam), -1)
        return h.reshape(len(z), len(rows), len(cols)) + self.D[np.ix_(rows, cols)][None]

    def dof_response(self, actuator: str, dof: int, f_hz: np.ndarray) -> np.ndarray:
        """Complex response [m/A or rad/A] of generalized coordinate ``dof`` (a DOF index: the state's
        position rows) at ``f_hz`` [Hz]."""
        if actuator not in self.actuators:
            raise KeyError(f"no actuator {actuator!r}; have {', '.join(self.actuators)}")
        b = self.B[:, [self.actuators.index(actuator)]]
        c = np.zeros((1, self.A.shape[0]))
        c[0, dof] = 1.0
        return self._response(b, c, np.zeros((1, 1)), f_hz)

    def _modes(self, f_hz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``A``'s eigenvalues and eigenvectors, and z = e^{j w dt} at ``f_hz`` [Hz]:
        H(z) = C V (z - lam)^-1 V^-1 B + D."""
        lam, V = np.linalg.eig(self.A)
        return lam, V, np.exp(1j * 2 * np.pi * np.asarray(f_hz, dtype=float) * self.dt)

    def _response(self, b: np.ndarray, c: np.ndarray, d: np.ndarray, f_hz: np.ndarray) -> np.ndarray:
        lam, V, z = self._modes(f_hz)
        cv = (c @ V).ravel()
        vb = np.linalg.solve(V, b).ravel()
        return (cv * vb / (z[:, None] - lam[None, :])).sum(axis=1) + d[0, 0]


def linearize(model: mujoco.MjModel, qpos: np.ndarray, *, eps: float = 1e-6) -> Linearization:
    """Linearize ``model`` at rest in ``qpos`` (zero velocity and control) with centred differences."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.qvel[:] = 0.0
    data.ctrl[:] = 0.0
    mujoco.mj_forward(model, data)
    nx = 2 * model.nv + model.na
    A = np.zeros((nx, nx))
    B = np.zeros((nx, model.nu))
    C = np.zeros((model.nsensordata, nx))
    D = np.zeros((model.nsensordata, model.nu))
    mujoco.mjd_transitionFD(model, data, eps, True, A, B, C, D)
    actuators = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu))
    rows = {}
    for s in range(model.nsensor):
        adr, dim = model.sensor_adr[s], model.sensor_dim[s]
        rows[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, s)] = slice(adr, adr + dim)
    return Linearization(A, B, C, D, float(model.opt.timestep), actuators, rows)


def linearize_frictionless(model: mujoco.MjModel) -> Linearization:
    """:func:`linearize` at ``home`` with the bearing friction off (the small-signal model of the scene;
    ``frictionloss`` is a constraint, not a linear element)."""
    m = copy.deepcopy(model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    return linearize(m, home_qpos(model))


@dataclass(frozen=True)
class ModalForm:
    """A discrete system in real modal form: ``blocks`` (1x1 real modes, 2x2 blocks ``[[Re, -Im], [Im,
    Re]]`` of complex pairs) on the diagonal of ``A``; ``B``, ``C``, ``D`` to match; ``modes_hz`` the natural
    frequency of each block, ``dropped_hz`` those of the modes left out (their static gain is in ``D``)."""

    blocks: list
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    modes_hz: np.ndarray
    dropped_hz: np.ndarray


def modal_form(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: float, *, step: int = 1,
               f_max_hz: float = np.inf, rel_tol: float = 1e-8) -> ModalForm:
    """``x' = A x + B u``, ``y = C x + D u`` at step ``dt`` [s] in real modal form, resampled to ``step`` x
    ``dt`` with the input held (exact ZOH: ``lambda^step``, ``sum_{i<step} lambda^i b``), trimmed.

    A mode is kept if it is below ``f_max_hz`` and its peak contribution ``|c b| / (1 - |lambda|)`` to some
    output from some input is above ``rel_tol`` of the largest for that pair; the dropped ones keep their
    static gain in ``D`` (``c b / (1 - lambda)``, at the original step).
    """
    lam, V = np.linalg.eig(A)
    bm, cm = np.linalg.solve(V, B), C @ V
    f_hz = np.abs(np.log(lam.astype(complex))) / (2 * np.pi * dt)
    sharp = 1.0 / np.maximum(1.0 - np.abs(lam), 1e-12)
    w = np.abs(cm[:, :, None] * bm[None, :, :]) * sharp[None, :, None]  # (outputs, modes, inputs)
    w = w / np.maximum(w.max(axis=1, keepdims=True), 1e-300)
    keep = (f_hz < f_max_hz) & (w.max(axis=(0, 2)) > rel_tol)
    drop = ~keep
    Dr = D + np.real(np.einsum("om,mi->oi", cm[:, drop] / (1.0 - lam[drop]), bm[drop]))
    lam_keep = lam[keep]
    lk = lam_keep ** step
    bk = bm[keep] * ((1.0 - lk) / (1.0 - lam_keep))[:, None] if step > 1 else bm[keep]
    ck = cm[:, keep]
    blocks, Bs, Cs, modes = [], [], [], []
    for j in np.flatnonzero(np.imag(lam_keep) >= 0):
        l, bj, cj = lk[j], bk[j], ck[:, j]
        if abs(lam_keep[j].imag) < 1e-14:
            blocks.append(np.array([[l.real]]))
            Bs.append(bj.real[None, :])
            Cs.append(cj.real[:, None])
        else:  # the pair z, conj(z) as (Re z, Im z); the output is 2 Re(c z)
            blocks.append(np.array([[l.real, -l.imag], [l.imag, l.real]]))
            Bs.append(np.vstack([bj.real, bj.imag]))
            Cs.append(np.column_stack([2 * cj.real, -2 * cj.imag]))
        modes.append(f_hz[keep][j])
    return ModalForm(blocks, np.vstack(Bs), np.hstack(Cs), Dr, np.array(modes),
                     np.unique(np.round(f_hz[drop & (np.imag(lam) >= 0)], 2)))
