"""The scenes' naming contract in one place: which MJCF element carries which quantity, per axis.

Every scene names its parts the same way (``models/README.md``): the actuation VCA ``disturbance_<axis>``
shakes the hand unit, the control VCA ``control_<axis>`` pushes its magnet ``moving_mass_<axis>``, the
encoders ``hand_unit_pos_<axis>`` / ``moving_mass_pos_<axis>`` read them, and the triaxial accelerometers
``hand_unit_acc`` / ``foup_acc`` carry one component per axis. Code outside hot loops goes through
:class:`twin.physics.Physics`; a hot loop resolves its indices once with :class:`Indices`.
"""
from __future__ import annotations

import mujoco
import numpy as np

from twin.errors import InputError

#: the axes a scene may drive, in the order of every per-axis array
AXES = ("x", "y")
#: the component order of a triaxial sensor
COMPONENTS = "xyz"

HOME = "home"
FRAME = "frame"
HAND_UNIT = "hand_unit"  # the hand unit's body and its free joint
FOUP = "foup"
HAND_UNIT_ACC = "hand_unit_acc"
FOUP_ACC = "foup_acc"
CABLES = ("cable_1", "cable_2", "cable_3")


def control(axis: str) -> str:
    """Actuator of the control VCA along ``axis`` (coil current [A])."""
    return f"control_{axis}"


def disturbance(axis: str) -> str:
    """Actuator of the actuation VCA along ``axis`` (coil current [A])."""
    return f"disturbance_{axis}"


def moving_mass(axis: str) -> str:
    """Slide joint and body of the control VCA's magnet along ``axis``."""
    return f"moving_mass_{axis}"


def disturbance_vca(axis: str) -> str:
    """Slide joint (the linear bearing) and body of the actuation VCA's coil along ``axis``."""
    return f"disturbance_vca_{axis}"


def frame(axis: str) -> str:
    """Slide joint of the testbed frame along ``axis``."""
    return f"frame_{axis}"


def clamp(axis: str) -> str:
    """Slide joint of the FOUP on its clamp along ``axis``."""
    return f"foup_clamp_{axis}"


def hoist_gripper(axis: str) -> str:
    """Tendon of the hoist-gripper bushing that locates the hand unit along ``axis``."""
    return f"hoist_gripper_{axis}"


def cable_site(cable: str, end: str) -> str:
    """Site at the ``top`` (on the frame) or ``bottom`` (on the hand unit) of a hoist cable of :data:`CABLES`."""
    return f"{cable}_{end}"


def hand_unit_pos(axis: str) -> str:
    """Encoder of the hand unit against the ground along ``axis`` [m]."""
    return f"hand_unit_pos_{axis}"


def moving_mass_pos(axis: str) -> str:
    """Encoder of the magnet relative to the hand unit along ``axis`` [m]."""
    return f"moving_mass_pos_{axis}"


def disturbance_force(axis: str) -> str:
    """Stinger force sensor along ``axis`` [N]."""
    return f"disturbance_force_{axis}"


def reading(sensor: str, axis: str) -> str:
    """A triaxial sensor's ``axis`` component as a plant names its readings (``foup_acc_x``)."""
    return f"{sensor}_{axis}"


def is_encoder(sensor: str) -> bool:
    """Whether a sensor (or reading) is one of the linear encoders (``hand_unit_pos_<axis>``,
    ``moving_mass_pos_<axis>``)."""
    return "_pos_" in sensor


def is_moving_mass(joint: str) -> bool:
    """Whether a joint is a control VCA magnet's slide (``moving_mass_<axis>``)."""
    return joint.startswith("moving_mass_")


def is_coil(actuator: str) -> bool:
    """Whether an actuator is a VCA coil driven by a current (``control_<axis>``, ``disturbance_<axis>``)."""
    return actuator.startswith(("control_", "disturbance_"))


def component(axis: str) -> int:
    """Index of ``axis`` in a triaxial sensor's reading."""
    return COMPONENTS.index(axis)


def has(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> bool:
    """Whether ``model`` has an element of kind ``obj`` named ``name``."""
    return mujoco.mj_name2id(model, obj, name) >= 0


def sensor_row(model: mujoco.MjModel, sensor: str, axis: str | None = None) -> int:
    """Row of ``data.sensordata`` holding ``sensor`` (its ``axis`` component for a triaxial one)."""
    s = model.sensor(sensor).id
    return int(model.sensor_adr[s]) + (0 if axis is None else component(axis))


def readings(model: mujoco.MjModel) -> dict[str, tuple[int, int]]:
    """Every reading of ``model``, in ``sensordata`` order: scalar sensors by name, triaxial ones as
    ``name_x|y|z`` -> (sensor id, ``sensordata`` row)."""
    out = {}
    for s in range(model.nsensor):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, s)
        adr, dim = int(model.sensor_adr[s]), int(model.sensor_dim[s])
        for c in range(dim):
            out[name if dim == 1 else f"{name}_{COMPONENTS[c]}"] = (s, adr + c)
    return out


class Indices:
    """The indices a closed loop needs, resolved once per model: sensordata rows of the encoders and the
    accelerometers' components, the actuators and the magnets' end stops, one entry per axis of ``axes``."""

    def __init__(self, model: mujoco.MjModel, axes: str):
        driven = [a for a in AXES if has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, disturbance(a))]
        if not isinstance(axes, str) or axes not in ("x", "y", "xy") or not set(axes) <= set(driven):
            raise InputError(f"axes {axes!r} must be 'x', 'y' or 'xy' (in that order), of the axes this scene "
                             f"drives: {''.join(driven)!r}")
        self.axes = axes
        self.hu = np.array([sensor_row(model, hand_unit_pos(a)) for a in axes])
        self.mm = np.array([sensor_row(model, moving_mass_pos(a)) for a in axes])
        self.hu_acc = np.array([sensor_row(model, HAND_UNIT_ACC, a) for a in axes])
        self.foup = (np.array([sensor_row(model, FOUP_ACC, a) for a in axes])
                     if has(model, mujoco.mjtObj.mjOBJ_SENSOR, FOUP_ACC) else None)
        self.ctrl = np.array([model.actuator(control(a)).id for a in axes])
        self.dist = np.array([model.actuator(disturbance(a)).id for a in axes])
        self.mm_range = np.array([model.jnt_range[model.joint(moving_mass(a)).id] for a in axes])
        #: the FOUP clamp slides' qpos addresses (-1: no clamp along that axis)
        self.clamp = np.array([model.jnt_qposadr[model.joint(clamp(a)).id]
                               if has(model, mujoco.mjtObj.mjOBJ_JOINT, clamp(a)) else -1 for a in axes])
