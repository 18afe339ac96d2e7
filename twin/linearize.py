"""Small-signal linearization of a scene around ``home`` with MuJoCo's own finite differences.

``mujoco.mjd_transitionFD`` gives the discrete-time state space (one ``timestep``) of
``x = [dq, qvel, act]`` with inputs ``ctrl`` and outputs ``sensordata``.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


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
        # diagonalize once: H(z) = c V (z - lam)^-1 V^-1 b + d
        lam, V = np.linalg.eig(A)
        cv = (c @ V).ravel()
        vb = np.linalg.solve(V, b).ravel()
        z = np.exp(1j * 2 * np.pi * np.asarray(f_hz, dtype=float) * self.dt)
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
