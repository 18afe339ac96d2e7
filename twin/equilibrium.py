"""Static equilibrium (the ``home`` rest state) of a scene under gravity with zero input."""
from __future__ import annotations

import copy

import mujoco
import numpy as np
from scipy.optimize import least_squares

from twin.names import HOME
from twin.scenes import home_qpos


def settle(model: mujoco.MjModel, qpos0: np.ndarray | None = None, *, tol: float = 1e-10) -> np.ndarray:
    """Return the rest configuration: ``qpos`` where every generalized force balances at ``qvel = 0``.

    Solved as a root of the generalized acceleration with SciPy's least squares over a tangent-space
    displacement (so the free joint's quaternion stays normalized).

    Parameters
    ----------
    model : mujoco.MjModel
    qpos0 : ndarray, optional
        Starting configuration; default ``model.qpos0``.
    tol : float
        Tolerance on the residual acceleration [m/s^2 or rad/s^2].
    """
    data = mujoco.MjData(model)
    base = np.array(model.qpos0 if qpos0 is None else qpos0, dtype=float)
    qpos = np.empty(model.nq)

    def configure(dq: np.ndarray) -> None:
        qpos[:] = base
        mujoco.mj_integratePos(model, qpos, dq, 1.0)
        data.qpos[:] = qpos
        data.qvel[:] = 0.0
        data.ctrl[:] = 0.0

    def residual(dq: np.ndarray) -> np.ndarray:
        configure(dq)
        mujoco.mj_forward(model, data)
        return data.qacc.copy()

    sol = least_squares(residual, np.zeros(model.nv), xtol=1e-15, ftol=1e-15, gtol=1e-15, x_scale=1e-3)
    configure(sol.x)
    if np.max(np.abs(residual(sol.x))) > max(tol, 1e-6):
        raise RuntimeError(f"no static equilibrium found: residual {np.max(np.abs(sol.fun)):.3g} m/s^2")
    return qpos.copy()


def resettle_home(model: mujoco.MjModel) -> None:
    """Move ``model``'s ``home`` keyframe to its static rest, in place, after its parameters changed.

    Settled from the old ``home`` with the bearing friction off: a Coulomb bearing at rest holds any force
    below its limit, so with friction every nearby pose would be a rest. Masses changed in the model reach
    the rest (``mj_setConst`` first).
    """
    mujoco.mj_setConst(model, mujoco.MjData(model))
    still = copy.deepcopy(model)
    still.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    model.key_qpos[model.key(HOME).id] = settle(still, home_qpos(model))
