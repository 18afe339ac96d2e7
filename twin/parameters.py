"""Physical parameters of a compiled scene, named, in SI, and their lumped equivalents (Figure 3-1).

The MJCF is the one source of truth; this module only reads it (and, for calibration, writes a
candidate into a compiled ``MjModel``).
"""
from __future__ import annotations

import mujoco
import numpy as np

from controllers.lumped_model import LumpedParameters
from twin import names
from twin.names import AXES, CABLES, has
from twin.scenes import has_foup


def _id(model, obj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise KeyError(f"scene has no {obj.name.removeprefix('mjOBJ_').lower()} named {name!r}")
    return i


def hanging_mass(model: mujoco.MjModel) -> float:
    """Mass carried by the hoist cables: hand unit, moving masses and FOUP [kg]."""
    return float(model.body_subtreemass[_id(model, mujoco.mjtObj.mjOBJ_BODY, names.HAND_UNIT)])


def cable_geometry(model: mujoco.MjModel, qpos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (top to bottom) and lengths [m] of the three cables in ``qpos`` (default qpos0)."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0 if qpos is None else qpos
    mujoco.mj_kinematics(model, data)
    units, lengths = [], []
    for cable in CABLES:
        top = data.site(names.cable_site(cable, "top")).xpos
        bottom = data.site(names.cable_site(cable, "bottom")).xpos
        d = bottom - top
        lengths.append(np.linalg.norm(d))
        units.append(d / lengths[-1])
    return np.array(units), np.array(lengths)


def cable_rest_length(model: mujoco.MjModel, stiffness: float) -> float:
    """Unstretched cable length [m] that carries the hanging weight at the nominal geometry."""
    units, lengths = cable_geometry(model)
    weight = hanging_mass(model) * -model.opt.gravity[2]
    tension = weight / np.sum(-units[:, 2])
    return float(np.mean(lengths) - tension / stiffness)


def suspension_matrices(model: mujoco.MjModel, qpos: np.ndarray | None = None,
                        eps: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping matrices (6x6, hand-unit free-joint dofs) of the hoist suspension.

    Centred finite differences of the cable forces and of gravity on the hanging assembly with respect to
    the hand unit's translation and rotation, everything else held: cable elasticity through the splay,
    the pendulum effect of the tension and the tilt coupling all come from the geometry.
    """
    data = mujoco.MjData(model)
    base = np.array(model.qpos0 if qpos is None else qpos, dtype=float)
    first = model.jnt_dofadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, names.HAND_UNIT)]
    dofs = np.arange(first, first + 6)

    def cable_and_gravity(dq: np.ndarray, dv: np.ndarray) -> np.ndarray:
        data.qpos[:] = base
        mujoco.mj_integratePos(model, data.qpos, dq, 1.0)
        data.qvel[:] = dv
        mujoco.mj_forward(model, data)
        # qfrc_passive on these dofs = cable tendon forces; gravity is in qfrc_bias (velocity terms ~ 0)
        return (data.qfrc_passive - data.qfrc_bias)[dofs].copy()

    K = np.zeros((6, 6))
    C = np.zeros((6, 6))
    zero = np.zeros(model.nv)
    for j, d in enumerate(dofs):
        step = zero.copy()
        step[d] = eps
        K[:, j] = -(cable_and_gravity(step, zero) - cable_and_gravity(-step, zero)) / (2 * eps)
        C[:, j] = -(cable_and_gravity(zero, step) - cable_and_gravity(zero, -step)) / (2 * eps)
    return 0.5 * (K + K.T), 0.5 * (C + C.T)


def cable_lateral(model: mujoco.MjModel, axis: str, qpos: np.ndarray | None = None) -> tuple[float, float]:
    """Lumped k3 [N/m], b3 [N s/m] of the hoist cables along ``axis``: the suspension condensed onto it.

    A static force along ``axis`` lets the hand unit translate, tilt and twist as the cables allow; k3 is
    that force over the translation (static condensation of :func:`suspension_matrices`), and b3 is the
    cable damping seen along the same deflection shape.
    """
    K, C = suspension_matrices(model, qpos)
    i = AXES.index(axis)
    compliance = np.linalg.solve(K, np.eye(6)[i])
    shape = compliance / compliance[i]
    return float(1.0 / compliance[i]), float(shape @ C @ shape)


def joint_spring(model: mujoco.MjModel, joint: str) -> tuple[float, float]:
    """(stiffness [N/m], damping [N s/m]) of a slide joint."""
    j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    return float(model.jnt_stiffness[j]), float(model.dof_damping[model.jnt_dofadr[j]])


def body_mass(model: mujoco.MjModel, body: str) -> float:
    return float(model.body_mass[_id(model, mujoco.mjtObj.mjOBJ_BODY, body)])


def lumped_parameters(model: mujoco.MjModel, axis: str = "x", qpos: np.ndarray | None = None) -> LumpedParameters:
    """The Figure 3-1 parameters of one axis, read from the compiled scene (at ``qpos``, default qpos0)."""
    k1, b1 = joint_spring(model, names.disturbance_vca(axis))
    k2, b2 = joint_spring(model, names.frame(axis))
    k3, b3 = cable_lateral(model, axis, qpos)
    foup = has_foup(model)
    k4, b4 = joint_spring(model, names.clamp(axis)) if foup else (0.0, 0.0)
    kmm, bmm = joint_spring(model, names.moving_mass(axis))
    # a moving mass on the other axis' bearing rides rigidly with the hand unit along this axis
    riders = sum(body_mass(model, names.moving_mass(a)) for a in AXES
                 if a != axis and has(model, mujoco.mjtObj.mjOBJ_BODY, names.moving_mass(a)))
    return LumpedParameters(
        M1=body_mass(model, names.HAND_UNIT) + body_mass(model, names.disturbance_vca(axis)) + riders,
        M2=body_mass(model, names.FRAME), k1=k1, b1=b1, k2=k2, b2=b2, k3=k3, b3=b3,
        M3=body_mass(model, names.FOUP) if foup else 0.0, k4=k4, b4=b4,
        m_mm=body_mass(model, names.moving_mass(axis)), k_mm=kmm, b_mm=bmm)
