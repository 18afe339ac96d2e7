"""System identification of a scene, as on the testbed: lock-in sweep, TF fit, time-domain validation.

Composes ``sysid`` (which only sees a plant) with the twin: the plant is :class:`twin.plant.TwinPlant`, and
the result is also checked against the twin's own ``mjd_transitionFD`` linearization.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.constants import SWEEP_AMPLITUDE_M, SWEEP_GRID_FOUP_HZ, SWEEP_GRID_HAND_UNIT_HZ
from sysid.csvio import frf_csv_text
from sysid.features import extrema, match_extrema
from sysid.fit import FIT_MIN_POINTS, FitResult, fit_transfer_function, phase_lag_deg
from sysid.linear_plant import LinearPlant
from sysid.plant import run_open_loop
from sysid.sweep import SweepResult, check_grid, frequency_grid, sweep
from sysid.validation import Validation, excitation_profile, validate
from twin import names
from twin.compare import finish_bode
from twin.errors import InputError
from twin.io import pyplot
from twin.linearize import linearize
from twin.plant import TwinPlant
from twin.scenes import has_foup, home_qpos, load_model

#: fine grid for the features of the fitted and linearized responses [Hz]
FEATURE_DF_HZ = 0.005


def default_grid(model: mujoco.MjModel) -> tuple[float, float, float]:
    """The thesis' grid for this configuration: 0.2-25 Hz without the FOUP, 0.2-15 Hz with it."""
    return SWEEP_GRID_FOUP_HZ if has_foup(model) else SWEEP_GRID_HAND_UNIT_HZ


def axis_names(model: mujoco.MjModel, axis: str) -> tuple[str, str]:
    """(actuation-VCA actuator, hand-unit encoder) of ``axis``; refuses an axis the scene does not drive."""
    if axis not in names.AXES:
        raise InputError(f"axis {axis!r} must be x or y")
    act, sen = names.disturbance(axis), names.hand_unit_pos(axis)
    if not names.has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, act):
        raise InputError(f"scene has no {act} actuator: axis {axis} is not driven in this scene")
    return act, sen


@dataclass
class SweepSetup:
    """A checked sweep request: everything is valid once this exists."""

    scene: object
    model: mujoco.MjModel
    plant: TwinPlant
    f_hz: np.ndarray
    actuator: str
    sensor: str
    structure: str
    friction: bool
    timestep: float | None
    target_amplitude_m: float


def prepare_sweep(scene, *, axis: str = "x", grid: tuple[float, float, float] | None = None,
                  friction: bool = False, timestep: float | None = None,
                  target_amplitude_m: float = SWEEP_AMPLITUDE_M) -> SweepSetup:
    """Check a sweep request before any simulation (bad input raises ``SceneError`` / ``InputError``).

    Parameters
    ----------
    scene : str or Path
    axis : {"x", "y"}
    grid : (fmin, fmax, df) [Hz], optional
        Default: the thesis' grid for the configuration; a None entry takes the default's value.
    friction : bool
        Bearing friction on (the testbed as measured); off, the twin is linear at small amplitude.
    timestep : float, optional
        Physics step for the sweep [s]; default the scene's own (1e-4 s). 2e-4 s halves the time and moves
        the frictionless twin's features by < 0.01 %; refused with friction (stick-slip depends on the step).
    target_amplitude_m : float
        Hand-unit amplitude the sweep current adapts to [m].
    """
    model = load_model(scene, friction=friction)
    if timestep is not None:
        if not (np.isfinite(timestep) and 0 < timestep <= 1e-3):
            raise InputError(f"timestep = {timestep} s must be in (0, 1e-3]")
        if friction and timestep != model.opt.timestep:
            # measured: at 2e-4 s the Bode lag holds but the stick-slip in time does not (lead 2 vs 11 deg)
            raise InputError(f"timestep = {timestep} s with friction: the bearing's Coulomb constraint depends "
                             f"on the step; sweep with friction at the scene's {model.opt.timestep:g} s")
        model.opt.timestep = timestep
    act, sen = axis_names(model, axis)
    if not (np.isfinite(target_amplitude_m) and target_amplitude_m > 0):
        raise InputError(f"sweep amplitude = {1e6 * target_amplitude_m:g} um must be > 0")
    coil = model.joint(names.disturbance_vca(axis))
    if coil.limited[0] and target_amplitude_m >= coil.range[1]:
        raise InputError(f"sweep amplitude = {1e6 * target_amplitude_m:g} um is beyond the actuation VCA's stroke "
                         f"(+-{1e6 * coil.range[1]:.0f} um in the scene): the hand unit cannot move that far")
    given = grid or (None, None, None)
    grid = tuple(d if g is None else g for g, d in zip(given, default_grid(model)))
    if all(g is not None and np.isfinite(g) and g > 0 for g in grid):
        check_grid(np.array([grid[1]]), float(model.opt.timestep))  # a top past Nyquist: said before the count
    f = check_grid(frequency_grid(*grid), float(model.opt.timestep))
    if f.size < FIT_MIN_POINTS:
        raise InputError(f"sweep grid {grid[0]:g}-{grid[1]:g} Hz every {grid[2]:g} Hz has {f.size} frequencies; the "
                         f"fit needs >= {FIT_MIN_POINTS}")
    home_qpos(model)  # the features are judged at the scene's rest: refused now, not after the sweep
    plant = TwinPlant(model, inputs=[act], outputs=[sen])
    return SweepSetup(scene, model, plant, f, act, sen, "3.11" if has_foup(model) else "3.2", friction, timestep,
                      target_amplitude_m)


def identify(setup: SweepSetup, *, validation_peak_m: float = 500e-6, seed: int = 0, progress: bool = True) -> dict:
    """Sweep, fit and validate one axis of a scene.

    Parameters
    ----------
    setup : SweepSetup
        From :func:`prepare_sweep`.
    validation_peak_m : float
        Peak hand-unit displacement of the fitted model under the validation excitation [m].
    seed : int
        Seed of the validation excitation.
    """
    f, act, sen = setup.f_hz, setup.actuator, setup.sensor
    result = sweep(setup.plant, f, input=act, output=sen, target_amplitude=setup.target_amplitude_m,
                   progress=progress)
    fit = fit_transfer_function(f, result.response, setup.structure)
    lin_model = load_model(setup.scene)
    lin_model.opt.timestep = setup.model.opt.timestep
    f_fine = np.arange(f[0], f[-1] + 1e-9, FEATURE_DF_HZ)
    lin = linearize(lin_model, home_qpos(lin_model)).frequency_response(act, sen, f_fine)
    ext_lin, ext_fit = extrema(f_fine, lin), extrema(f_fine, fit.response(f_fine))
    val = _validation(setup.model, fit, act, sen, validation_peak_m, seed)
    return {"sweep": result, "fit": fit, "structure": setup.structure, "f_fine": f_fine, "linearization": lin,
            "features": {"fit": ext_fit, "linearization": ext_lin,
                         "resonance_rel_error": match_extrema(ext_fit["resonances_hz"], ext_lin["resonances_hz"]),
                         "antiresonance_rel_error": match_extrema(ext_fit["antiresonances_hz"],
                                                                  ext_lin["antiresonances_hz"])},
            "phase": phase_lag_deg(f, result.response, fit), "validation": val, "friction": setup.friction}


def _validation(model, fit: FitResult, act: str, sen: str, peak_m: float, seed: int) -> Validation:
    """The twin (as swept) and the fitted TF under the same excitation (Figures 3-4, 3-6, 3-8)."""
    dt = float(model.opt.timestep)
    unit = excitation_profile(3.0, dt, 1.0, seed)
    y = run_open_loop(LinearPlant(fit.tf(), dt, [act], [sen]), unit, [act], [sen])
    current = unit * peak_m / np.max(np.abs(y))
    return validate(TwinPlant(model, inputs=[act], outputs=[sen]), fit.tf(), current, input=act, output=sen)


def fit_report(ident: dict) -> dict:
    """``fit.json``: the contract's keys plus the features, phase lag and validation figures."""
    fit: FitResult = ident["fit"]
    sw: SweepResult = ident["sweep"]
    val: Validation = ident["validation"]
    return {
        "num": fit.num.tolist(), "den": fit.den.tolist(), "poles_hz": fit.poles_hz, "zeros_hz": fit.zeros_hz,
        "phase_lag_deg": ident["phase"]["phase_lag_deg"],
        "phase_lag_deg_p10_p90": ident["phase"]["phase_lag_deg_p10_p90"],
        "tf_units": "num/den: hand-unit displacement [m] per actuation-VCA coil current [A]",
        "structure": f"eq {ident['structure']}",
        "zero_factors": [q.tolist() for q in fit.zero_factors], "pole_factors": [q.tolist() for q in fit.pole_factors],
        "gain": fit.gain, "fit_rms_db": fit.rms_db,
        "features": ident["features"], "friction": ident["friction"],
        "sweep": {"input": sw.input, "output": sw.output, "dt_s": sw.dt, "n_frequencies": len(sw.f_hz),
                  "simulated_s": sw.simulated_s, "wall_s": sw.wall_s,
                  "output_amplitude_m_min_max": [float(sw.output_amplitude.min()), float(sw.output_amplitude.max())],
                  **sw.meta},
        "validation": {"nrmse": val.nrmse, **val.lead},
    }


def frf_csv(sw: SweepResult) -> str:
    """``frf.csv``: ``f_hz,mag,phase_deg`` (mag in m/A; :func:`sysid.csvio.read_frf_csv` reads it)."""
    return frf_csv_text(sw.f_hz, sw.response)


def bode_figure(ident: dict, title: str):
    plt = pyplot()

    sw, fit, ff = ident["sweep"], ident["fit"], ident["f_fine"]
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    hf = fit.response(ff)
    ax_m.semilogx(sw.f_hz, 20 * np.log10(sw.magnitude * 1e6), "r.", ms=4, label="lock-in sweep (twin)")
    ax_m.semilogx(ff, 20 * np.log10(np.abs(hf) * 1e6), "k-", lw=1.4, label=f"fit, eq {ident['structure']} structure")
    ax_m.semilogx(ff, 20 * np.log10(np.abs(ident["linearization"]) * 1e6), "b--", lw=1.0,
                  label="twin linearization (friction off)")
    ax_p.semilogx(sw.f_hz, sw.phase_deg, "r.", ms=4)
    ax_p.semilogx(ff, np.degrees(np.unwrap(np.angle(hf))), "k-", lw=1.4)
    ax_p.semilogx(ff, np.degrees(np.unwrap(np.angle(ident["linearization"]))), "b--", lw=1.0)
    ax_p.set_title(f"measured lags the fit by {ident['phase']['phase_lag_deg']:.1f} deg (median)", fontsize=9)
    finish_bode(fig, ax_m, ax_p, title)
    return fig


def validation_figure(val: Validation, title: str):
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(val.t, val.plant * 1e6, "k-", lw=1.0, label="twin")
    ax.plot(val.t, val.model * 1e6, "r--", lw=1.0, label="fitted TF (on the twin where they agree)")
    for key, color, label in (("t1_s", "r", "fitted TF's extrema t1, t2 (eq 3.9)"), ("t2_s", "r", None),
                              ("t3_s", "k", "the twin's matching extremum t3 (eq 3.10)")):
        ax.axvline(val.lead[key], color=color, ls=":", lw=0.8, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("x_HU [um]")
    ax.set_title(f"{title}: NRMSE {val.nrmse:.3f}, model lead {val.lead['lead_deg']:.1f} deg "
                 f"at {val.lead['omega_rad_s']:.1f} rad/s (eqs 3.9-3.10)", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
