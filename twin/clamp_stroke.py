"""The FOUP clamp's limited stroke: the clamp ends the FOUP bumps into (thesis section 3.1, assumption 4).

The lumped model (Figure 3-1) gives the clamp spring-damper an unlimited stroke. On the twin the FOUP's
clamp slides (``foup_clamp_x`` / ``foup_clamp_y``) end, ``gap_m`` either side of rest, on a stop: a MuJoCo
joint limit whose reference acceleration is a mass-normalized spring-damper (``solreflimit`` given as
``-stiffness -damping``), so an impact lasts ``contact_s`` and rebounds at ``restitution`` times its
approach speed whatever masses meet. Inside the gap nothing changes: the linearization at ``home`` (and so
every fitted transfer function) is the same with and without the stop.

:func:`sweep_travel_m` is the clamp travel the thesis' 200 um sweep asks for (largest near the FOUP's
anti-resonance, where the FOUP swings several times the hand unit's amplitude): a gap below it would bend
the identified transfer functions, so the calibration keeps the gap above it.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from twin import names
from twin.linearize import linearize
from twin.names import has
from twin.plant import open_loop_rollout

#: impedance of the stop (solimplimit): near-hard from the first 0.1 mm, so the stop acts as its spring-damper
STOP_SOLIMP = (0.99, 0.99, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class ClampStop:
    """The clamp ends: free travel ``gap_m`` [m] either side of rest, an impact of ``contact_s`` [s] and a
    rebound of ``restitution`` times the approach speed (0 < restitution < 1)."""

    gap_m: float
    contact_s: float
    restitution: float

    def __post_init__(self):
        for label, v, ok in (("gap_m", self.gap_m, self.gap_m > 0), ("contact_s", self.contact_s, self.contact_s > 0),
                             ("restitution", self.restitution, 0 < self.restitution < 1)):
            if not (np.isfinite(v) and ok):
                raise ValueError(f"clamp stop {label} = {v} must be " +
                                 ("in (0, 1)" if label == "restitution" else "> 0"))

    @property
    def damping_ratio(self) -> float:
        """The stop's damping ratio: a damped half cycle that rebounds at ``restitution``."""
        ln = np.log(self.restitution)
        return float(-ln / np.sqrt(np.pi ** 2 + ln ** 2))

    def solref(self) -> tuple[float, float]:
        """MuJoCo ``solreflimit`` as ``(-stiffness [1/s^2], -damping [1/s])`` of the mass-normalized stop: a
        half cycle of its damped oscillation lasts ``contact_s``."""
        zeta = self.damping_ratio
        wn = np.pi / self.contact_s / np.sqrt(1.0 - zeta ** 2)
        return -float(wn ** 2), -float(2.0 * zeta * wn)

    @classmethod
    def from_solref(cls, gap_m: float, solref) -> ClampStop:
        """The stop written as ``range = (-gap_m, gap_m)`` and ``solreflimit = solref`` (negative pair)."""
        k, b = -float(solref[0]), -float(solref[1])
        if not (k > 0 and b > 0):
            raise ValueError(f"clamp stop solreflimit {tuple(solref)} must be (-stiffness, -damping), both < 0")
        wn = np.sqrt(k)
        zeta = b / (2.0 * wn)
        if zeta >= 1.0:
            raise ValueError(f"clamp stop solreflimit {tuple(solref)} is overdamped (damping ratio {zeta:.3g})")
        return cls(gap_m, float(np.pi / (wn * np.sqrt(1.0 - zeta ** 2))),
                   float(np.exp(-zeta * np.pi / np.sqrt(1.0 - zeta ** 2))))

    def equivalent_stiffness_n_per_m(self, mass_kg: float) -> float:
        """The stop's spring [N/m] for a body of ``mass_kg`` (the FOUP against the hand unit: their reduced mass)."""
        return float(-self.solref()[0] * mass_kg)


def clamp_axes(model: mujoco.MjModel) -> str:
    """Axes along which the scene has a FOUP clamp slide."""
    return "".join(a for a in names.AXES if has(model, mujoco.mjtObj.mjOBJ_JOINT, names.clamp(a)))


def read_stop(model: mujoco.MjModel, axis: str) -> ClampStop | None:
    """The stop of the clamp along ``axis`` (None: unlimited stroke, or no clamp)."""
    if axis not in clamp_axes(model):
        return None
    j = model.joint(names.clamp(axis)).id
    if not model.jnt_limited[j]:
        return None
    lo, hi = model.jnt_range[j]
    return ClampStop.from_solref(float(min(-lo, hi)), model.jnt_solref[j])


def apply_stop(model: mujoco.MjModel, stop: ClampStop | None) -> None:
    """Give every clamp slide of ``model`` the stop ``stop`` (None: unlimited stroke), in place."""
    for a in clamp_axes(model):
        j = model.joint(names.clamp(a)).id
        if stop is None:
            model.jnt_limited[j] = 0
            continue
        model.jnt_limited[j] = 1
        model.jnt_range[j] = (-stop.gap_m, stop.gap_m)
        model.jnt_solref[j] = stop.solref()
        model.jnt_solimp[j] = STOP_SOLIMP


def clamp_travel_per_hand_unit(model: mujoco.MjModel, qpos: np.ndarray, f_hz: np.ndarray) -> dict[str, np.ndarray]:
    """Per clamp axis: |clamp slide / hand-unit displacement| of the linearized twin driven by that axis'
    actuation VCA, at ``f_hz`` [Hz] (the clamp travel per metre of hand-unit amplitude)."""
    lin = linearize(model, qpos)
    out = {}
    for a in clamp_axes(model):
        if not has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.disturbance(a)):
            continue
        dof = int(model.jnt_dofadr[model.joint(names.clamp(a)).id])
        clamp = lin.dof_response(names.disturbance(a), dof, f_hz)
        hand_unit = lin.frequency_response(names.disturbance(a), names.hand_unit_pos(a), f_hz)
        out[a] = np.abs(clamp / hand_unit)
    return out


def sweep_travel_m(model: mujoco.MjModel, qpos: np.ndarray, amplitude_m: float, f_hz: np.ndarray) -> float:
    """Largest clamp travel [m] of a sweep over ``f_hz`` [Hz] that holds the hand unit at ``amplitude_m``
    [m] (thesis eqs 3.5-3.7), on any driven clamp axis, from the linearization at ``qpos``."""
    travel = clamp_travel_per_hand_unit(model, qpos, f_hz)
    return float(amplitude_m * max(np.max(v) for v in travel.values()))


def played_travel_m(model: mujoco.MjModel, current_a: np.ndarray, axes: str,
                    qpos: np.ndarray | None = None) -> dict[str, float]:
    """Largest clamp travel from rest [m] per clamp axis while the actuation VCAs of ``axes`` play ``current_a``
    ``(n, len(axes))`` [A] from ``home``, the control VCAs at zero: one ``mujoco.batch`` rollout recording
    ``qpos`` (:func:`twin.plant.open_loop_rollout`), or its ``qpos`` when the caller has rolled it out already.
    Empty for a scene without a clamp."""
    clamps = clamp_axes(model)
    if not clamps:
        return {}
    home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME)
    adr = np.array([model.jnt_qposadr[model.joint(names.clamp(a)).id] for a in clamps])
    rest = (model.key_qpos[home] if home >= 0 else model.qpos0)[adr]
    q = (open_loop_rollout(model, current_a, axes)["qpos"] if qpos is None else qpos)[:, adr]
    return {a: float(np.max(np.abs(q[:, i] - rest[i]))) for i, a in enumerate(clamps)}


def open_loop_clamp(model, current_a: np.ndarray, axes: str, qpos: np.ndarray | None = None) -> dict:
    """How far ``current_a`` ``(n, len(axes))`` [A] on the actuation VCAs of ``axes`` drives each FOUP clamp
    open loop on ``model`` (control VCAs at zero, from ``home``): per axis of ``axes`` that has a clamp with ends,
    ``{"clamp_travel_peak_m", "clamp_gap_m"}`` [m], the largest travel from rest against the gap to the clamp's
    ends; empty (and nothing simulated) without such a clamp. ``qpos``: that open loop's
    :func:`twin.plant.open_loop_rollout` positions, when the caller has them."""
    stops = {a: stop for a in axes if (stop := read_stop(model, a)) is not None}
    if not stops:
        return {}
    travel = played_travel_m(model, current_a, axes, qpos)
    return {a: {"clamp_travel_peak_m": travel[a], "clamp_gap_m": stop.gap_m} for a, stop in stops.items()}


def reaches_ends(axis: dict) -> bool:
    """Whether one axis of an :func:`open_loop_clamp` result (or any dict with its ``clamp_travel_peak_m`` and
    ``clamp_gap_m``) reaches the clamp's ends; an axis without them does not."""
    return axis.get("clamp_travel_peak_m", 0.0) >= axis.get("clamp_gap_m", np.inf)


def on_clamp_ends(clamp: dict) -> bool:
    """Whether an :func:`open_loop_clamp` result reaches the clamp's ends on some axis."""
    return any(reaches_ends(m) for m in clamp.values())
