"""The twin's own small-signal model, in the form :func:`controllers.lqg.design` takes.

From ``mjd_transitionFD`` at ``home`` (friction off); inputs the axes' control and disturbance currents,
outputs :data:`controllers.lqg.OUTPUTS` per axis; put in real modal form and trimmed to the modes some
current excites and some output sees, the static part of the others kept.
"""
from __future__ import annotations

import mujoco
import numpy as np
from scipy.linalg import block_diag

from controllers.lqg import OUTPUTS, DiscretePlant
from twin import names
from twin.linearize import linearize_frictionless, modal_form


def twin_plant(model: mujoco.MjModel, axes: str, *, rel_tol: float = 1e-8) -> DiscretePlant:
    """The linearized twin of ``axes`` at its step; ``d`` = the disturbance coil currents [A]."""
    lin = linearize_frictionless(model)
    m = len(axes)
    cols = [lin.actuators.index(names.control(a)) for a in axes] + \
        [lin.actuators.index(names.disturbance(a)) for a in axes]
    where = {"x_hu": lambda a: lin.sensor_rows[names.hand_unit_pos(a)].start,
             "stroke": lambda a: lin.sensor_rows[names.moving_mass_pos(a)].start,
             "a_hu": lambda a: lin.sensor_rows[names.HAND_UNIT_ACC].start + names.component(a),
             "a_foup": lambda a: lin.sensor_rows[names.FOUP_ACC].start + names.component(a)}
    rows = [where[q](a) for q in OUTPUTS[:4] for a in axes]
    v = np.zeros((m, lin.A.shape[0]))
    for j, a in enumerate(axes):  # the magnet's joint velocity
        v[j, model.nv + model.jnt_dofadr[model.joint(names.moving_mass(a)).id]] = 1.0
    mf = modal_form(lin.A, lin.B[:, cols], np.vstack([lin.C[rows], v]),
                    np.vstack([lin.D[rows][:, cols], np.zeros((m, 2 * m))]), lin.dt, rel_tol=rel_tol)
    gear = float(model.actuator_gear[model.actuator(names.disturbance(axes[0])).id, 0])
    return DiscretePlant(block_diag(*mf.blocks), mf.B[:, :m], mf.B[:, m:], mf.C, mf.D[:, :m], mf.D[:, m:],
                         float(lin.dt), d_per_newton=1.0 / gear)
