"""Calibrate a scene's free physical parameters against its thesis transfer function, or a measured response.

Target: the twin's own small-signal response (``mujoco.mjd_transitionFD`` at the settled ``home`` state,
input ``disturbance_x`` [A], output ``hand_unit_pos_x`` [m]) must match the thesis TF of the scene's X
axis (eq 3.8, 3.12, 3.13) in shape: log-magnitude least squares after one gain normalization, with the
phase weighted in as well. The anchors (12 kg hand unit + FOUP, 1 kg moving mass, coil mass, cable
geometry) are fixed; the free knobs are the frame modal mass, stiffness and damping, the actuation-VCA
spring and damper, the hoist cables' axial stiffness and damping and the FOUP clamp.

A last step gives the FOUP clamp its ends (:mod:`twin.clamp_stroke`): the gap is the clamp travel the
thesis' 200 um sweep asks for, with :data:`STOP_GAP_MARGIN` (a smaller gap bends the identified transfer
function: measured on ``foup_x``, a 0.6 mm gap moves the first resonance by 20 %); an impact lasts eq 5.1's
pulse (:data:`controllers.constants.FOUP_PULSE_WIDTH_S`) and rebounds at :data:`STOP_RESTITUTION`.

The Y axis has no thesis TF: it mirrors X (same VCA, frame and clamp values), as the thesis designs
the Y controller "by the same procedure".

Run ``oht-twin calibrate SCENE [SCENE ...]`` (or ``python -m twin.calibrate``) to rewrite the scenes'
``<default>`` values and the ``home`` keyframe in place (atomically). With ``--frf FRF.csv`` the target is a
response measured on another testbed (:func:`target_response`), fitted from the scene's own values and held to
them where the response does not tell (:data:`PRIOR_WEIGHT`); ``--out`` writes a self-contained copy
(:func:`write_scene`).
"""
from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import least_squares

from controllers.constants import (
    FOUP_PULSE_WIDTH_S,
    FRICTION_LAG_DEG,
    SCENE_TF,
    SWEEP_AMPLITUDE_M,
    SWEEP_GRID_FOUP_HZ,
)
from controllers.lumped_model import LumpedParameters, transfer_function_311
from controllers.thesis_models import THESIS_TFS
from sysid.features import MEASURED_PROMINENCE_DB, extrema, gain_normalization_db, magnitude_db, rms_db_error
from twin import names
from twin import parameters as P
from twin.clamp_stroke import STOP_SOLIMP, ClampStop, apply_stop, sweep_travel_m
from twin.equilibrium import settle
from twin.errors import InputError
from twin.io import write_atomic
from twin.linearize import linearize
from twin.names import CABLES, has
from twin.scenes import has_foup, load_model, resolve_scene, scene_name

#: grid the fit runs on [Hz]
FIT_DF_HZ = 0.05
#: phase weight: degrees of phase error that cost as much as 1 dB of magnitude error
PHASE_DEG_PER_DB = 10.0
#: weight of the log-magnitude slope error (dB per grid step): keeps sharp resonance/anti-resonance
#: pairs, which are a small share of the band-wide RMS, from being smoothed away
SLOPE_WEIGHT = 4.0
#: clamp gap over the sweep's largest steady clamp travel: room for the amplitude adaptation's overshoot where the
#: gain changes fast; only the start transients of the sweep's blocks (the hand unit at up to 1.9x its target)
#: still graze the stop, which moves the measured response by 3e-4 (tests/test_clamp_stroke.py)
STOP_GAP_MARGIN = 1.15
#: rebound of an impact on the clamp end over its approach speed (assumption: no thesis number shows a rebound,
#: and at the gap above the thesis' open-loop pairs cannot set it: from 0.2 to 0.8 their medians do not move)
STOP_RESTITUTION = 0.5
#: a measured frequency response must cover at least this share of the band its scene's fit runs on ...
MIN_FRF_BAND_SHARE = 0.5
#: ... and hold at least this many of its points in it
MIN_FRF_POINTS_IN_BAND = 20
#: fitted to a measured response, each knob's log-distance from the scene's value costs this much in the fit's
#: units (dB, or 10 deg): a knob the response does not tell stays near the scene's, one it tells moves (a 10 %
#: change costs what a 0.01 dB error at one point does; at 0.01 a response that carries a bearing's friction
#: pulled `foup_x`'s frame to 9 kg of 141 and its spring to 5.8x, at an RMS no better)
PRIOR_WEIGHT = 0.1
#: ... and no knob goes further than this factor from it, either way: a testbed like the scene's
FRF_KNOB_RANGE = 3.0
#: a fitted response's gain this far from the twin's is named [dB]
GAIN_WARN_DB = 1.0


@dataclass(frozen=True)
class Knob:
    """One free parameter: MJCF default class, element, attribute, and its bounds."""

    name: str
    cls: str
    element: str
    attribute: str
    lower: float
    upper: float


def knobs_for(model: mujoco.MjModel) -> list[Knob]:
    knobs = [
        Knob("frame_mass_kg", "frame_modal_mass", "geom", "mass", 1.0, 300.0),
        Knob("frame_stiffness_Npm", "frame_x", "joint", "stiffness", 100.0, 1e6),
        Knob("frame_damping_Nspm", "frame_x", "joint", "damping", 0.1, 1e4),
        Knob("vca_spring_Npm", "actuation_vca_x", "joint", "stiffness", 100.0, 1e6),
        Knob("vca_damping_Nspm", "actuation_vca_x", "joint", "damping", 0.01, 1e4),
        Knob("gripper_stiffness_Npm", "hoist_gripper", "tendon", "stiffness", 10.0, 1e6),
        Knob("gripper_damping_Nspm", "hoist_gripper", "tendon", "damping", 0.01, 1e4),
    ]
    if has_foup(model):
        knobs += [Knob("clamp_stiffness_Npm", "clamp_x", "joint", "stiffness", 10.0, 1e6),
                  Knob("clamp_damping_Nspm", "clamp_x", "joint", "damping", 0.01, 1e4)]
    return knobs


def bearing_friction_n(compliance_m_per_n: float, lag_deg: float, amplitude_m: float = SWEEP_AMPLITUDE_M) -> float:
    """Coulomb friction [N] of the actuation-VCA bearing that lags the response by ``lag_deg`` at low frequency.

    Describing function: at amplitude X a Coulomb force Fc acts as a force 4 Fc / (pi X) times the velocity
    direction, so x/F = H / (1 + j a H) with a = 4 Fc / (pi X); below the first resonance H is about its
    static compliance and the lag is atan(a H(0)).
    """
    return float(np.pi * amplitude_m * np.tan(np.radians(lag_deg)) / (4.0 * compliance_m_per_n))


#: classes that copy an X value to Y (no thesis TF for Y)
MIRRORS = {"frame_x": "frame_y", "actuation_vca_x": "actuation_vca_y", "clamp_x": "clamp_y"}


def apply(model: mujoco.MjModel, values: dict[str, float]) -> None:
    """Write knob values (by knob name) into a compiled model, as the XML would compile them."""
    def joint(name, stiffness=None, damping=None):
        if not has(model, mujoco.mjtObj.mjOBJ_JOINT, name):
            return
        j = model.joint(name).id
        if stiffness is not None:
            model.jnt_stiffness[j] = stiffness
        if damping is not None:
            model.dof_damping[model.jnt_dofadr[j]] = damping

    model.body_mass[model.body(names.FRAME).id] = values["frame_mass_kg"]
    for ax in names.AXES:
        joint(names.frame(ax), values["frame_stiffness_Npm"], values["frame_damping_Nspm"])
        joint(names.disturbance_vca(ax), values["vca_spring_Npm"], values["vca_damping_Nspm"])
        if "clamp_stiffness_Npm" in values:
            joint(names.clamp(ax), values["clamp_stiffness_Npm"], values["clamp_damping_Nspm"])
    for ax in names.AXES:
        t = model.tendon(names.hoist_gripper(ax)).id
        model.tendon_stiffness[t] = values["gripper_stiffness_Npm"]
        model.tendon_damping[t] = values["gripper_damping_Nspm"]
    if "clamp_gap_m" in values:
        apply_stop(model, ClampStop(values["clamp_gap_m"], values["clamp_contact_s"], values["clamp_restitution"]))
    rest = P.cable_rest_length(model, float(model.tendon_stiffness[model.tendon(CABLES[0]).id]))
    for c in CABLES:
        model.tendon_lengthspring[model.tendon(c).id] = rest
    mujoco.mj_setConst(model, mujoco.MjData(model))


def knob_values(model: mujoco.MjModel) -> dict[str, float]:
    """The knobs' values (by knob name) in a compiled model, X axis: what :func:`apply` writes."""
    def joint(name):
        j = model.joint(name).id
        return float(model.jnt_stiffness[j]), float(model.dof_damping[model.jnt_dofadr[j]])

    g = model.tendon(names.hoist_gripper("x")).id
    vals = {"frame_mass_kg": float(model.body_mass[model.body(names.FRAME).id])}
    vals["frame_stiffness_Npm"], vals["frame_damping_Nspm"] = joint(names.frame("x"))
    vals["vca_spring_Npm"], vals["vca_damping_Nspm"] = joint(names.disturbance_vca("x"))
    vals["gripper_stiffness_Npm"] = float(model.tendon_stiffness[g])
    vals["gripper_damping_Nspm"] = float(model.tendon_damping[g])
    if has_foup(model):
        vals["clamp_stiffness_Npm"], vals["clamp_damping_Nspm"] = joint(names.clamp("x"))
    return vals


def twin_response(model: mujoco.MjModel, f_hz: np.ndarray, qpos: np.ndarray | None = None) -> np.ndarray:
    """disturbance_x [A] -> hand_unit_pos_x [m] of the linearized twin at ``qpos`` (default: settle)."""
    q = settle(model) if qpos is None else qpos
    return linearize(model, q).frequency_response(names.disturbance("x"), names.hand_unit_pos("x"), f_hz)


def _residual(h: np.ndarray, ref: np.ndarray, f_hz: np.ndarray | None = None) -> np.ndarray:
    """Log-magnitude [dB] after one gain normalization, phase and slope errors of ``h`` against ``ref``. The slope
    is per grid step of :data:`FIT_DF_HZ`, or on another grid ``f_hz`` per that much where its steps are longer."""
    err = magnitude_db(h) - magnitude_db(ref)
    err -= err.mean()
    ph = np.degrees(np.angle(h / ref))
    # per FIT_DF_HZ on a coarser grid; on a finer one per step, as a difference over less would amplify the
    # response's point-to-point noise
    slope = np.diff(err) if f_hz is None else np.diff(err) * np.minimum(1.0, FIT_DF_HZ / np.diff(f_hz))
    return np.concatenate([err, ph / PHASE_DEG_PER_DB, SLOPE_WEIGHT * slope])


def initial_values(model: mujoco.MjModel, f_hz: np.ndarray, ref: np.ndarray) -> dict[str, float]:
    """Fit the lumped model (eq 3.2 / corrected 3.11) to the target response ``ref`` at ``f_hz`` (the thesis TF,
    or a measured one), then map it to MJCF values."""
    base = P.lumped_parameters(model, "x")
    foup = base.M3 > 0
    free = ["M2", "k1", "b1", "k2", "b2", "k3", "b3"] + (["k4", "b4"] if foup else [])
    x0 = np.log([20.0, 3e4, 20.0, 8e3, 40.0, 5e3, 20.0] + ([1.5e3, 10.0] if foup else []))

    def lumped(x):
        kw = {n: float(v) for n, v in zip(free, np.exp(x))}
        return LumpedParameters(**{**base.__dict__, **kw})

    def res(x):
        tf = transfer_function_311(lumped(x))
        h = tf(2j * np.pi * f_hz)
        return _residual(h, ref)

    best = min((least_squares(res, x0 + d, method="trf") for d in (0.0, 0.7, -0.7)), key=lambda s: s.cost)
    lp = lumped(best.x)
    # k3, b3 = cables (pendulum + their damping, condensed) + hoist gripper along x
    probe = {"frame_mass_kg": lp.M2, "frame_stiffness_Npm": lp.k2, "frame_damping_Nspm": lp.b2,
             "vca_spring_Npm": lp.k1, "vca_damping_Nspm": lp.b1, "gripper_stiffness_Npm": 0.0,
             "gripper_damping_Nspm": 0.0, **({"clamp_stiffness_Npm": lp.k4, "clamp_damping_Nspm": lp.b4} if foup else {})}
    apply(model, probe)
    k_cables, b_cables = P.cable_lateral(model, "x")
    return {**probe, "gripper_stiffness_Npm": max(lp.k3 - k_cables, 50.0),
            "gripper_damping_Nspm": max(lp.b3 - b_cables, 0.1)}


def target_response(scene: str, frf: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The response a scene is fitted to over its thesis TF's band: the thesis TF every :data:`FIT_DF_HZ`, or a
    measured ``frf`` ``(f_hz, response)`` [Hz, m/A] at its own frequencies in that band (interpolating a lightly
    damped peak between them would fit the interpolation). A measured response that covers less than
    :data:`MIN_FRF_BAND_SHARE` of the band, or holds fewer than :data:`MIN_FRF_POINTS_IN_BAND` points in it, is
    refused."""
    eq = SCENE_TF[scene_name(scene)]
    lo, hi = THESIS_TFS[eq].band_hz
    if frf is None:
        f_hz = np.arange(lo, hi + 1e-9, FIT_DF_HZ)
        return f_hz, THESIS_TFS[eq].response(f_hz)
    f_in, h_in = (np.asarray(v) for v in frf)
    if not (f_in.ndim == 1 and f_in.shape == h_in.shape and f_in.size >= MIN_FRF_POINTS_IN_BAND
            and np.all(np.isfinite(f_in)) and np.all(np.isfinite(h_in)) and np.all(f_in > 0)
            and np.all(np.diff(f_in) > 0) and np.all(np.abs(h_in) > 0)):
        raise InputError(f"a frequency response is (f_hz, response) of one length, {MIN_FRF_POINTS_IN_BAND} points or "
                         f"more, finite, f_hz > 0 and strictly increasing, |response| > 0")
    inside = (f_in >= lo) & (f_in <= hi)
    f_fit = f_in[inside]
    if len(f_fit) < MIN_FRF_POINTS_IN_BAND or f_fit[-1] - f_fit[0] < MIN_FRF_BAND_SHARE * (hi - lo):
        raise InputError(f"the frequency response has {int(inside.sum())} points in {lo:g}-{hi:g} Hz, where the fit of "
                         f"{scene_name(scene)} runs (its thesis TF's band; the response spans {f_in[0]:g}-"
                         f"{f_in[-1]:g} Hz): it needs {MIN_FRF_POINTS_IN_BAND} or more over at least "
                         f"{100 * MIN_FRF_BAND_SHARE:.0f} % of that band")
    return f_fit, h_in[inside]


def calibrate(scene: str, *, frf: tuple[np.ndarray, np.ndarray] | None = None, friction_lag_deg: float | None = None,
              verbose: bool = True) -> tuple[dict[str, float], np.ndarray]:
    """Fit one scene to its thesis TF, or to a measured frequency response ``frf`` ``(f_hz, response)`` [Hz, m/A]
    of ``disturbance_x`` to ``hand_unit_pos_x`` (:func:`target_response`); returns the knob values and the
    settled ``home`` qpos. The fit is of the shape (one gain normalization). The bearing's Coulomb friction is
    set to lag the response by ``friction_lag_deg`` at low frequency (:func:`bearing_friction_n`); None: the
    thesis' lag (:data:`controllers.constants.FRICTION_LAG_DEG`) for its TF, and none for a measured response,
    whose own friction its fitted dampers then hold (a friction on top would count it twice). A measured response
    is fitted from the scene's values, held to them (:data:`PRIOR_WEIGHT`) and within :data:`FRF_KNOB_RANGE` of
    them; one that leaves the fitted twin without a rest raises :class:`InputError`."""
    model = load_model(scene)
    eq = SCENE_TF[scene_name(scene)]
    lo = THESIS_TFS[eq].band_hz[0]
    f_hz, ref = target_response(scene, frf)
    knobs = knobs_for(model)
    # the thesis TF: from the lumped model's fit. A measured response: from the scene as it is, and held to it
    # where the response does not tell (PRIOR_WEIGHT)
    start = initial_values(model, f_hz, ref) if frf is None else knob_values(model)
    x0 = np.log([np.clip(start[k.name], k.lower * 1.01, k.upper / 1.01) for k in knobs])
    # linearized at qpos0, or, for a response measured where the testbed hangs at rest, at the scene's rest
    q_fit = model.qpos0.copy() if frf is None else settle(model)

    def values(x):
        return {k.name: float(v) for k, v in zip(knobs, np.exp(x))}

    def res(x):
        apply(model, values(x))
        if frf is None:
            return _residual(twin_response(model, f_hz, q_fit), ref)
        return np.concatenate([_residual(twin_response(model, f_hz, q_fit), ref, f_hz),
                               PRIOR_WEIGHT * (x - x0)])

    # a measured response is fitted to its end: from the scene's values the start is far (the peaks apart) and the
    # valleys long, and with the default tolerances and a 1e-4 difference step the fit stops on their floor (on
    # foup_x a frame of 97 kg in place of 141 kg); the thesis TF's fit keeps the settings it was calibrated with
    settings = (dict(diff_step=1e-4) if frf is None else dict(diff_step=1e-6, xtol=1e-12, ftol=1e-12, gtol=1e-12))
    lower, upper = np.log([k.lower for k in knobs]), np.log([k.upper for k in knobs])
    if frf is not None:  # a testbed like the scene's: each knob within FRF_KNOB_RANGE of the scene's value
        lower = np.maximum(lower, x0 - np.log(FRF_KNOB_RANGE))
        upper = np.minimum(upper, x0 + np.log(FRF_KNOB_RANGE))
    sol = least_squares(res, np.clip(x0, lower, upper), bounds=(lower, upper), method="trf", x_scale=1.0, verbose=0,
                        **settings)
    vals = values(sol.x)
    apply(model, vals)
    try:
        home = settle(model)
    except RuntimeError as exc:  # a fit driven to where the twin has no rest: the response is not what it says
        if frf is None:
            raise
        raise InputError(f"the twin fitted to the response has no rest ({exc}): is the response the hand unit's "
                         f"position per actuation-VCA current, in m/A?") from None
    gear = float(model.actuator(names.disturbance("x")).gear[0])
    static = abs(twin_response(model, np.array([lo]), home)[0]) / gear  # at the band's foot, as the thesis' lag
    lag = (FRICTION_LAG_DEG[eq] if frf is None else 0.0) if friction_lag_deg is None else friction_lag_deg
    vals["bearing_friction_N"] = bearing_friction_n(static, lag)
    if has_foup(model):
        vals.update(clamp_stop_values(model, home))
    if verbose:
        rms = np.sqrt(np.mean(sol.fun[: len(f_hz)] ** 2))
        target = f"eq {eq}" if frf is None else f"the measured response at {f_hz[0]:g}-{f_hz[-1]:g} Hz"
        where = "qpos0" if frf is None else "the scene's rest"
        print(f"{scene}: {target}, RMS {rms:.3f} dB (at {where}) " + ", ".join(f"{k}={v:.6g}" for k, v in vals.items()))
    return vals, home


def fit_report(model: mujoco.MjModel, home: np.ndarray, f_hz: np.ndarray, ref: np.ndarray) -> dict:
    """How a calibrated model's linearization at ``home`` meets the target ``ref`` on ``f_hz``: the RMS
    log-magnitude error after one gain normalization [dB], that gain (the twin over the target [dB]; for a
    measured response in m/A it says how far the actuation VCA's force per ampere or a mass is off), and both
    curves' resonances and anti-resonances that stand out by :data:`MEASURED_PROMINENCE_DB` [Hz] (a measured
    response's noise has bumps of its own)."""
    h = twin_response(model, f_hz, home)
    return {"f_hz_range": [float(f_hz[0]), float(f_hz[-1])], "rms_db": rms_db_error(h, ref),
            "twin_over_target_db": -gain_normalization_db(h, ref),
            "target": extrema(f_hz, ref, MEASURED_PROMINENCE_DB), "twin": extrema(f_hz, h, MEASURED_PROMINENCE_DB)}


def frf_fit_lines(scene: str, path, frf: tuple[np.ndarray, np.ndarray], vals: dict[str, float], home: np.ndarray,
                  friction_lag_deg: float | None = None) -> list[str]:
    """What a fit to a measured response ``frf`` (read from ``path``) did, for the console: how the twin meets it
    (:func:`fit_report`), each knob from the scene's value to the fitted one (``vals``), the bearing's
    friction (``friction_lag_deg`` as :func:`calibrate` took it), the clamp gap; and warnings for a count of
    resonances the twin does not match, knobs at the fit's range, a response of the other sign, and a gain more
    than :data:`GAIN_WARN_DB` off."""
    model = load_model(scene)
    before = knob_values(model)  # the scene's own, read before the fit's values go in
    scene_gap_m = float(model.jnt_range[model.joint(names.clamp("x")).id][1]) if has_foup(model) else None
    apply(model, vals)
    f_hz, ref = target_response(scene, frf)
    rep = fit_report(model, home, f_hz, ref)

    def hz(curve, key):
        return ", ".join(f"{v:.2f}" for v in rep[curve][key]) or "none"

    eq = SCENE_TF[scene_name(scene)]
    lines = [f"{scene_name(scene)}: fitted to {path} at {f_hz[0]:g}-{f_hz[-1]:g} Hz ({len(f_hz)} points): RMS "
             f"{rep['rms_db']:.3f} dB after one gain of {rep['twin_over_target_db']:+.2f} dB (the twin over the "
             f"response)",
             f"  resonances {hz('target', 'resonances_hz')} -> {hz('twin', 'resonances_hz')} Hz, anti-resonances "
             f"{hz('target', 'antiresonances_hz')} -> {hz('twin', 'antiresonances_hz')} Hz (the response's -> the "
             f"twin's)",
             "  " + ", ".join(f"{k} {before[k]:.5g} -> {vals[k]:.5g} "
                              f"({f'{100 * (vals[k] / before[k] - 1):+.1f} %' if before[k] else 'from 0'})"
                              for k in before),
             (f"  bearing friction {vals['bearing_friction_N']:.3g} N, lagging the response by {friction_lag_deg:g} "
              f"deg at 200 um (--friction-lag-deg; the thesis' eq {eq}: {FRICTION_LAG_DEG[eq]:g} deg)")
             if friction_lag_deg else
             ("  bearing friction none: the response's own friction is in the fitted dampers (--friction-lag-deg "
              f"adds a Coulomb friction of that lag at 200 um; the thesis' eq {eq}: {FRICTION_LAG_DEG[eq]:g} deg)")]
    if "clamp_gap_m" in vals:
        lines.append(f"  clamp gap {1e6 * vals['clamp_gap_m']:.0f} um ({STOP_GAP_MARGIN:g} x the fitted clamp's travel "
                     f"in the 200 um sweep; the scene's {1e6 * scene_gap_m:.0f} um)")
    counts = {c: (len(rep[c]["resonances_hz"]), len(rep[c]["antiresonances_hz"])) for c in ("target", "twin")}
    if counts["target"] != counts["twin"]:
        lines.append(f"  warning: the response has {counts['target'][0]} resonances and {counts['target'][1]} "
                     f"anti-resonances in the band, the fitted twin {counts['twin'][0]} and {counts['twin'][1]}: a "
                     f"response of another scene, frequencies not in Hz or a phase not in degrees?")
    bounds = {k.name: (k.lower, k.upper) for k in knobs_for(model)}

    def at_edge(k: str) -> bool:  # within 1e-6 of the fit's range about the scene's value, or of a knob's own bound
        edges = [bounds[k][0], bounds[k][1]] + ([before[k] / FRF_KNOB_RANGE, before[k] * FRF_KNOB_RANGE]
                                                 if before[k] else [])
        return any(abs(np.log(vals[k] / e)) < 1e-6 for e in edges if e > 0)

    edge = [k for k in before if at_edge(k)]
    if edge:
        lines.append(f"  warning: {', '.join(edge)} ended at the fit's range ({FRF_KNOB_RANGE:g}x the scene's value, "
                     f"or the knob's own bound): the response asks for a testbed unlike the scene's there")
    lag = float(np.degrees(np.angle(ref[0] / twin_response(model, f_hz[:1], home)[0])))
    if abs(lag) > 90:
        lines.append(f"  warning: at {f_hz[0]:g} Hz the response's phase is {lag:+.0f} deg off the twin's: a current "
                     f"or a sensor of the other sign (add 180 to phase_deg), or a phase not in degrees?")
    gain_db = rep["twin_over_target_db"]
    if abs(gain_db) > GAIN_WARN_DB:
        unit = "; a ratio like this is a unit's: mm/A, or m/s^2 per A?" if abs(gain_db) > 40 else ""
        lines.append(f"  warning: at the fitted shape the twin moves {10 ** (gain_db / 20):.3g}x ({gain_db:+.1f} dB) "
                     f"as far per ampere as the response says: the actuation VCA's force per ampere (its gear, "
                     f"{model.actuator(names.disturbance('x')).gear[0]:g} N/A in the scene) or a mass differs from "
                     f"the testbed's, or the response is not in m/A{unit}")
    return lines


def clamp_stop_values(model: mujoco.MjModel, home: np.ndarray) -> dict[str, float]:
    """The clamp ends' knobs: the gap (:data:`STOP_GAP_MARGIN` over the 200 um sweep's clamp travel on the
    FOUP scenes' grid), eq 5.1's pulse as the contact time, and :data:`STOP_RESTITUTION`."""
    lo, hi, df = SWEEP_GRID_FOUP_HZ
    travel = sweep_travel_m(model, home, SWEEP_AMPLITUDE_M, np.arange(lo, hi + 1e-9, df / 10.0))
    return {"clamp_gap_m": STOP_GAP_MARGIN * travel, "clamp_contact_s": FOUP_PULSE_WIDTH_S,
            "clamp_restitution": STOP_RESTITUTION}


def _fmt(v: float) -> str:
    return f"{v:.6g}"


def write_scene(scene: str, vals: dict[str, float], home: np.ndarray, out: str | Path | None = None) -> Path:
    """Rewrite the scene file's calibrated ``<default>`` classes and ``home`` keyframe (atomic); with ``out``, write
    a calibrated copy there instead, one self-contained file (MuJoCo's own ``MjSpec.to_xml``, its includes in
    it), that loads from any folder."""
    path = resolve_scene(scene)
    if out is None:
        dest = path
        tree = ET.parse(path, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    else:
        dest = Path(out).resolve()
        tree = ET.ElementTree(ET.fromstring(mujoco.MjSpec.from_file(str(path)).to_xml()))
    root = tree.getroot()
    model = load_model(scene)
    classes = {d.get("class"): d for d in root.iter("default") if d.get("class")}
    for knob in knobs_for(model):
        targets = [knob.cls] + ([MIRRORS[knob.cls]] if knob.cls in MIRRORS else [])
        for cls in targets:
            if cls not in classes:
                continue
            elem = classes[cls].find(knob.element)
            elem.set(knob.attribute, _fmt(vals[knob.name]))
    apply(model, vals)
    for cls in ("actuation_vca_x", "actuation_vca_y"):
        if cls in classes:
            classes[cls].find("joint").set("frictionloss", _fmt(vals["bearing_friction_N"]))
    if "clamp_gap_m" in vals:
        stop = ClampStop(vals["clamp_gap_m"], vals["clamp_contact_s"], vals["clamp_restitution"])
        for cls in ("clamp_x", "clamp_y"):
            if cls in classes:
                joint = classes[cls].find("joint")
                joint.set("range", f"{_fmt(-stop.gap_m)} {_fmt(stop.gap_m)}")
                joint.set("solreflimit", " ".join(_fmt(v) for v in stop.solref()))
                joint.set("solimplimit", " ".join(_fmt(v) for v in STOP_SOLIMP))
    classes["cable"].find("tendon").set("springlength", _fmt(model.tendon_lengthspring[model.tendon(CABLES[0]).id, 0]))
    keyframe = root.find("keyframe")
    if keyframe is None:
        keyframe = ET.SubElement(root, "keyframe")
        keyframe.text, keyframe.tail = "\n    ", "\n"
    key = keyframe.find(f"key[@name='{names.HOME}']")
    if key is None:
        key = ET.SubElement(keyframe, "key", {"name": names.HOME})
        key.tail = "\n  "
    key.set("qpos", " ".join(f"{v:.9g}" for v in home))
    # the mode an ordinary write gives (a temporary file of one's own would be the owner's alone), or the one the
    # file being rewritten has
    mode = dest.stat().st_mode & 0o777 if dest.exists() else None
    write_atomic(dest, ET.tostring(root, encoding="unicode") + "\n")
    if mode is not None:
        os.chmod(dest, mode)
    return dest


if __name__ == "__main__":  # python -m twin.calibrate: the same as oht-twin calibrate
    from twin.cli import main

    sys.exit(main(["calibrate", *sys.argv[1:]]))
