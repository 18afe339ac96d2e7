"""The control VCA: its stroke, force and moving mass, read off a scene or given, and a scene resized to it.

One :class:`Actuator` per scene (both axes alike). The thesis' VCA (33 N peak, +-11.2 mm, a 1 kg magnet,
:mod:`controllers.constants`) is the default; the controllers read what they need from the scene
(:func:`scene_actuator`), so a resized scene (:func:`with_actuator`) carries its actuator to them.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.constants import CONTROL_MOVING_MASS_KG, CONTROL_PEAK_FORCE_N, CONTROL_STROKE_M
from twin import names
from twin.equilibrium import resettle_home
from twin.errors import InputError
from twin.metrics import momentum_capacity_ns

#: what a scene says of its control VCA and a shaped-filter file records of the one it was trained for
ACTUATOR_KEYS = ("stroke_m", "current_limit_a", "moving_mass_kg")


@dataclass(frozen=True)
class Actuator:
    """An inertial (moving-magnet) actuator per axis.

    Attributes
    ----------
    force_n : float
        Peak force [N] (thesis: 33 N).
    stroke_m : float
        Half-stroke, centre to end stop [m] (thesis: 11.2 mm).
    moving_mass_kg : float
        Moving magnet [kg] (thesis: 1 kg).
    stroke_margin : float
        Share of the stroke a plan may use (the end stop itself is an impact).
    """

    force_n: float = CONTROL_PEAK_FORCE_N
    stroke_m: float = CONTROL_STROKE_M
    moving_mass_kg: float = CONTROL_MOVING_MASS_KG
    stroke_margin: float = 0.95

    def __post_init__(self) -> None:
        for name in ("force_n", "stroke_m", "moving_mass_kg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0) or (name != "force_n" and v == 0):
                raise InputError(f"actuator {name} = {v!r} must be {'>= 0' if name == 'force_n' else '> 0'}")
        if not 0 < self.stroke_margin <= 1:
            raise InputError(f"actuator stroke_margin = {self.stroke_margin!r} must be in (0, 1]")

    def momentum_ns(self) -> float:
        """Eq 5.1: ``sqrt(2 x m F)`` [N s], the most momentum the actuator can give in one push."""
        return momentum_capacity_ns(self.stroke_m, self.moving_mass_kg, self.force_n)


THESIS_ACTUATOR = Actuator()


def scene_actuator(model: mujoco.MjModel, axis: str = "x") -> dict:
    """The control VCA of ``axis`` as the scene has it: ``stroke_m`` (joint range) [m], ``current_limit_a``
    (force range / gear) [A] and ``moving_mass_kg`` [kg] (:data:`ACTUATOR_KEYS`)."""
    act = model.actuator(names.control(axis)).id
    return {"stroke_m": float(model.jnt_range[model.joint(names.moving_mass(axis)).id][1]),
            "current_limit_a": float(model.actuator_forcerange[act][1] / model.actuator_gear[act, 0]),
            "moving_mass_kg": float(model.body(names.moving_mass(axis)).mass[0])}


def moved_mass_kg(model: mujoco.MjModel, axes: str) -> float:
    """What the control VCAs of ``axes`` push against: the hand unit's subtree without their magnets (hand unit
    + FOUP) [kg]."""
    magnets = [model.jnt_bodyid[model.joint(names.moving_mass(a)).id] for a in axes]
    return float(model.body_subtreemass[model.body(names.HAND_UNIT).id] - sum(model.body_mass[b] for b in magnets))


def control_axes(model: mujoco.MjModel) -> list[str]:
    """The axes with a control VCA in ``model``."""
    return [a for a in names.AXES if names.has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.control(a))]


def with_actuator(model: mujoco.MjModel, actuator: Actuator) -> mujoco.MjModel:
    """A copy of ``model`` whose control VCAs have ``actuator``'s moving mass, stroke and peak force (the
    coil's force constant, the gear, is kept; its current range follows the force). If a magnet's mass
    changed, ``home`` moves to the new rest (:func:`twin.equilibrium.resettle_home`: heavier magnets stretch
    the cables, ~0.8 mm for 2 kg more, and starting from the old pose rings the FOUP at ~0.1 m/s^2 before
    any disturbance)."""
    m = copy.deepcopy(model)
    resettle = False
    for axis in control_axes(m):
        i = m.actuator(names.control(axis)).id
        body = m.body(names.moving_mass(axis)).id
        resettle |= bool(m.body_mass[body] != actuator.moving_mass_kg)
        m.body_mass[body] = actuator.moving_mass_kg
        m.jnt_range[m.joint(names.moving_mass(axis)).id] = (-actuator.stroke_m, actuator.stroke_m)
        gear = float(m.actuator_gear[i, 0])
        m.actuator_forcerange[i] = (-actuator.force_n, actuator.force_n)
        m.actuator_ctrlrange[i] = (-actuator.force_n / gear, actuator.force_n / gear)
    mujoco.mj_setConst(m, mujoco.MjData(m))
    if resettle:
        resettle_home(m)
    return m


def resized(model: mujoco.MjModel, actuator: Actuator) -> mujoco.MjModel:
    """``model`` itself if its control VCAs already have ``actuator``'s stroke, peak force and moving mass
    (the scene as it is, bit for bit), else :func:`with_actuator`."""
    for axis in control_axes(model):
        have = scene_actuator(model, axis)
        force = have["current_limit_a"] * float(model.actuator_gear[model.actuator(names.control(axis)).id, 0])
        if not (np.isclose(have["stroke_m"], actuator.stroke_m, rtol=1e-9, atol=0)
                and np.isclose(force, actuator.force_n, rtol=1e-9, atol=0)
                and np.isclose(have["moving_mass_kg"], actuator.moving_mass_kg, rtol=1e-9, atol=0)):
            return with_actuator(model, actuator)
    return model


def describe(actuator: dict) -> str:
    """One line of a :func:`scene_actuator` dict: stroke, current limit, magnet."""
    return (f"{actuator['stroke_m'] * 1e3:g} mm stroke, {actuator['current_limit_a']:.3g} A, a "
            f"{actuator['moving_mass_kg']:g} kg magnet")
