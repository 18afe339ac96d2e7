"""Thesis TF vs lumped linear model vs multibody twin, in frequency and in time.

Frequency domain: the thesis' printed TF of the scene's X axis, or a testbed's measured response, the Figure
3-1 lumped model built from the scene's own parameters, and the twin's ``mjd_transitionFD`` linearization at
``home``; resonances, anti-resonances and RMS log-magnitude errors after one gain normalization (the thesis' gain
units are not stated: the normalization gain, thesis units -> m/A, is reported; a measured response is in m/A and
is drawn as measured, the twin's gain over it reported).

Time domain: the same force profile into the twin and the lumped model, at small amplitude (where they must
agree), at large amplitude (pendulum and cable-geometry nonlinearity, moving mass near its end stops) and at
large amplitude with bearing friction on; overlaid, with NRMSE.

Amplitude sweep (scenes with a FOUP): the same force profile scaled so that the lumped model's hand-unit peak
steps from 50 um to 1.5 mm; the FOUP acceleration peak per hand-unit peak of both. The lumped model's is one
number at every amplitude (it is linear, its clamp has no ends); the twin's leaves it where the FOUP starts to
bump into the clamp ends (:mod:`twin.clamp_stroke`), and that amplitude is where the linear model stops holding.
"""
from __future__ import annotations

import os
import textwrap
from dataclasses import dataclass

import control
import mujoco
import numpy as np
from mujoco import batch as mjbatch

from controllers.constants import SCENE_TF
from controllers.lumped_model import lumped_ss
from controllers.thesis_models import THESIS_TFS
from sysid.features import MEASURED_PROMINENCE_DB, extrema, gain_normalization_db, match_extrema, rms_db_error
from sysid.progress import progress_bar
from sysid.sweep import check_grid
from sysid.validation import excitation_profile, nrmse
from twin import names
from twin.clamp_stroke import read_stop
from twin.errors import DivergenceError, SceneError
from twin.io import pyplot
from twin.linearize import linearize
from twin.parameters import lumped_parameters
from twin.physics import Physics
from twin.scenes import home_qpos, load_model, require_foup, scene_name

DF_HZ = 0.01
#: hand-unit peaks of the amplitude sweep, set on the lumped model [m]: from a quarter of the sweeps' 200 um to
#: twice the thesis' travel peaks
AMPLITUDES_M = tuple(np.geomspace(50e-6, 1.5e-3, 20))
#: the linear model holds while the twin's FOUP peak per hand-unit peak stays within this share of its value at
#: the smallest amplitude
LINEAR_TOLERANCE = 0.10
#: samples recorded per batch call of the twin's copies (~0.4 MB per copy on the shipped scenes, whatever the
#: duration)
_STRETCH = 2000


@dataclass
class FrequencyComparison:
    f_hz: np.ndarray
    reference: np.ndarray  # the thesis TF normalized to m/A, or a measured response [m/A]
    lumped: np.ndarray  # m/A
    twin: np.ndarray  # m/A
    eq: str | None  # the thesis equation; None for a measured response
    gain_db: float  # thesis units -> m/A; for a measured response the twin over it



def thesis_eq(scene) -> str:
    """The thesis equation a scene is compared with (:data:`controllers.constants.SCENE_TF`, by the scene's name);
    :class:`SceneError` for a scene of another name."""
    name = scene_name(scene)
    if name not in SCENE_TF:
        raise SceneError(f"{scene}: scene {name!r} has no thesis transfer function to fit or compare against (the shipped "
                         f"scenes are {', '.join(f'{k} (eq {v})' for k, v in SCENE_TF.items())}; a copy of one "
                         f"keeps its name: scene_<name>.xml)")
    return SCENE_TF[name]


def frequency_comparison(scene: str, frf: tuple[np.ndarray, np.ndarray] | None = None) -> FrequencyComparison:
    """The scene's twin and lumped model beside its thesis TF (every :data:`DF_HZ` over the TF's band), or beside
    a measured response ``frf`` ``(f_hz, response)`` [Hz, m/A] of ``disturbance_x`` to ``hand_unit_pos_x`` at its
    own frequencies (a scene of any name)."""
    model = load_model(scene)
    if frf is None:
        eq = thesis_eq(scene)
        lo, hi = THESIS_TFS[eq].band_hz
        f = np.arange(lo, hi + 1e-9, DF_HZ)
    else:
        eq, f = None, check_grid(frf[0], float(model.opt.timestep))  # the twin is read below its Nyquist
    home = home_qpos(model)
    gear = float(model.actuator(names.disturbance("x")).gear[0])
    twin = linearize(model, home).frequency_response(names.disturbance("x"), names.hand_unit_pos("x"), f)
    sys = lumped_ss(lumped_parameters(model, "x", home))
    lumped = gear * control.frequency_response(sys[0, 0], 2 * np.pi * f).complex.ravel()
    if frf is not None:
        measured = np.asarray(frf[1], dtype=complex)
        return FrequencyComparison(f, measured, lumped, twin, None, gain_normalization_db(measured, twin))
    raw = THESIS_TFS[eq].response(f)
    g = gain_normalization_db(raw, twin)
    return FrequencyComparison(f, raw * 10 ** (g / 20), lumped, twin, eq, g)


def frequency_report(fc: FrequencyComparison) -> dict:
    """Each curve's resonances and anti-resonances [Hz], and the lumped model's and the twin's RMS log-magnitude
    error [dB] and feature errors against the reference curve (``thesis``, or ``measured``) and each other."""
    ref = "thesis" if fc.eq is not None else "measured"
    prominence = {} if fc.eq is not None else {"prominence_db": MEASURED_PROMINENCE_DB}
    curves = ((ref, fc.reference), ("lumped", fc.lumped), ("twin", fc.twin))
    ext = {k: extrema(fc.f_hz, h, **prominence) for k, h in curves}
    out = {"band_hz": [float(fc.f_hz[0]), float(fc.f_hz[-1])], "curves": {}}
    if fc.eq is not None:
        out.update(thesis_eq=fc.eq, thesis_gain_to_m_per_A_db=fc.gain_db)
    else:
        out.update(points=len(fc.f_hz), feature_prominence_db=MEASURED_PROMINENCE_DB, twin_over_measured_db=fc.gain_db,
                   lumped_over_measured_db=gain_normalization_db(fc.reference, fc.lumped))
    for key, h in curves:
        entry = dict(ext[key])
        if key != ref:
            entry[f"rms_db_vs_{ref}"] = rms_db_error(h, fc.reference)
            entry["resonance_rel_error"] = match_extrema(ext[key]["resonances_hz"], ext[ref]["resonances_hz"])
            entry["antiresonance_rel_error"] = match_extrema(ext[key]["antiresonances_hz"],
                                                             ext[ref]["antiresonances_hz"])
        out["curves"][key] = entry
    out["curves"]["twin"]["rms_db_vs_lumped"] = rms_db_error(fc.twin, fc.lumped)
    return out


def simulate_twin(model: mujoco.MjModel, force_n: np.ndarray) -> np.ndarray:
    """Hand-unit X position [m] (ideal encoder) of the twin driven by ``force_n`` on disturbance_x from home."""
    return simulate_twin_yaw(model, force_n)[0]


def simulate_twin_yaw(model: mujoco.MjModel, force_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hand-unit X position [m] (ideal encoder) and the hand unit's yaw about the vertical [rad], both from
    their rest values, of the twin driven by ``force_n`` [N] on disturbance_x from home: ``(samples,)`` each for
    one force profile, ``(runs, samples)`` for one per row (the copies stepped side by side)."""
    force = np.asarray(force_n, dtype=float)
    physics = Physics.from_model(model)
    physics.reset_to_home()
    hu_row = names.sensor_row(model, names.hand_unit_pos("x"))
    hand_unit = model.body(names.HAND_UNIT).id
    rest = physics.hand_unit_position("x")
    home_inv = np.empty(4)  # the home orientation's inverse
    mujoco.mju_negQuat(home_inv, physics.data.ptr.xquat[hand_unit])
    rows = np.atleast_2d(force)
    x, yaw = np.empty(rows.shape), np.empty(rows.shape)
    for k0, rec in _stretches(model, rows, ("sensordata", "xquat")):
        m = rec["sensordata"].shape[1]
        x[:, k0:k0 + m] = rec["sensordata"][:, :, hu_row] - rest
        q = rec["xquat"][:, :, hand_unit]
        # the rotation since home, home_inv * q (Hamilton product), and its angle about the vertical
        w0, v0 = home_inv[0], home_inv[1:]
        w1, v1 = q[..., 0], q[..., 1:]
        rel_w = w0 * w1 - v1 @ v0
        rel_v = w0 * v1 + w1[..., None] * v0 + np.cross(v0, v1)
        yaw[:, k0:k0 + m] = np.arctan2(2.0 * (rel_w * rel_v[..., 2] + rel_v[..., 0] * rel_v[..., 1]),
                                       1.0 - 2.0 * (rel_v[..., 1] ** 2 + rel_v[..., 2] ** 2))
    for series in (x, yaw):
        if not np.all(np.isfinite(series)):
            c, k = np.unravel_index(int(np.argmax(~np.isfinite(series))), series.shape)
            raise DivergenceError(f"twin simulation diverged at t = {k * model.opt.timestep:.4f} s (copy {c}): "
                                  f"{names.hand_unit_pos('x')}")
    return (x[0], yaw[0]) if force.ndim == 1 else (x, yaw)


def _stretches(model: mujoco.MjModel, force_n: np.ndarray, record: tuple[str, ...], *, progress: bool = False,
               desc: str = "twin"):
    """``(first sample, records)`` per stretch of :data:`_STRETCH` samples (the last one shorter): copies of the
    twin from home, one per row of ``force_n`` ``(runs, samples)`` [N] on disturbance_x, stepped side by side on a
    ``mujoco.batch`` (one thread per core), ``record`` as ``Batch.rollout`` takes it. The records are overwritten
    by the next stretch. Raises :class:`DivergenceError` once a copy raised a MuJoCo warning (the batch stops
    that copy there, and MuJoCo resets a state whose acceleration is bad), and ValueError on an empty or
    non-finite ``force_n``."""
    if force_n.ndim != 2 or force_n.shape[1] < 1 or not np.all(np.isfinite(force_n)):
        raise ValueError("force_n must be (runs, samples) of finite forces [N], with at least one sample")
    runs, n = force_n.shape
    batch = mjbatch.Batch(model, nsim=runs, nthread=max(1, min(runs, os.cpu_count() or 1)))
    batch.reset(keyframe=model.key(names.HOME).id)
    act = model.actuator(names.disturbance("x")).id
    current = force_n / Physics.from_model(model).force_constants("x").disturbance
    dt = float(model.opt.timestep)
    chunk = min(n, _STRETCH)
    ctrl = np.zeros((runs, chunk, model.nu))

    out = None  # the first stretch's records, recorded into again by every further stretch of the same length
    with progress_bar(total=n * runs, desc=desc, unit="sample", enabled=progress) as bar:
        for k0 in range(0, n, chunk):
            m = min(chunk, n - k0)
            if m < chunk:  # the last stretch, shorter
                ctrl, out = ctrl[:, :m].copy(), None
            ctrl[:, :, act] = current[:, k0:k0 + m]
            out = rec = batch.rollout(m, control=ctrl, record=record, out=out)
            warned = np.asarray(batch.warning)[:, :, 1].any(axis=1)
            if warned.any():
                c = int(np.argmax(warned))
                # the stretch's end: MuJoCo's reset of a bad state has already put the copy's own clock back
                raise DivergenceError(f"twin simulation diverged before t = {(k0 + m) * dt:.4f} s (copy {c}, peak "
                                      f"force {np.abs(force_n[c]).max():.3g} N): MuJoCo warning")
            yield k0, rec
            bar.update(m * runs)


def twin_foup_peaks(model: mujoco.MjModel, force_n: np.ndarray, *, progress: bool = False,
                    desc: str = "amplitude sweep") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Peaks, each from its rest value, of the hand-unit X displacement [m], the FOUP X acceleration [m/s^2] and
    the clamp-X travel [m] of the twin from home under each row of ``force_n`` ``(runs, samples)`` [N] on
    disturbance_x: one copy per row on a ``mujoco.batch`` (one thread per core), read in stretches so that no
    whole time series is kept. The same steps, sample for sample, as one copy driven from Python.

    Raises
    ------
    ValueError
        ``force_n`` has no sample or is not finite.
    DivergenceError
        A copy raised a MuJoCo warning (the batch stops that copy there, and MuJoCo resets a state whose
        acceleration is bad) or a reading is not finite: the copy, its row and the time are named.
    """
    force_n = np.atleast_2d(np.asarray(force_n, dtype=float))
    physics = Physics.from_model(model)
    physics.reset_to_home()
    labels = (names.hand_unit_pos("x"), names.FOUP_ACC, names.clamp("x"))
    hu_row = names.sensor_row(model, labels[0])
    foup_row = names.sensor_row(model, labels[1])
    clamp = int(model.jnt_qposadr[model.joint(labels[2]).id])
    rest = (physics.hand_unit_position("x"), physics.foup_acceleration("x"), physics.data.qpos[clamp])
    dt = float(model.opt.timestep)
    peaks = np.zeros((3, len(force_n)))
    for k0, rec in _stretches(model, force_n, ("sensordata", "qpos"), progress=progress, desc=desc):
        got = (rec["sensordata"][:, :, hu_row], rec["sensordata"][:, :, foup_row], rec["qpos"][:, :, clamp])
        for i, (series, r) in enumerate(zip(got, rest)):
            if not np.all(np.isfinite(series)):
                c, k = np.unravel_index(int(np.argmax(~np.isfinite(series))), series.shape)
                raise DivergenceError(f"twin simulation diverged at t = {(k0 + k) * dt:.4f} s (copy {c}): {labels[i]}")
            np.maximum(peaks[i], np.abs(series - r).max(axis=1), out=peaks[i])
    return peaks[0], peaks[1], peaks[2]


def amplitude_sweep(scene, *, amplitudes_m=AMPLITUDES_M, duration_s: float = 4.0, seed: int = 0,
                    progress: bool = False) -> dict:
    """FOUP peak per hand-unit peak of the twin and the lumped model under one seeded force profile scaled to
    each of ``amplitudes_m`` (the lumped model's hand-unit peak [m]); see the module docstring.

    Returns the per-amplitude peaks and ratios [1/s^2], the twin's largest clamp travel [m], the clamp's gap [m]
    and ``onset_hand_unit_m``: the twin's hand-unit peak at the first amplitude whose ratio leaves the smallest
    amplitude's by more than :data:`LINEAR_TOLERANCE` (None if none does), ``linear_up_to_hand_unit_m`` the one
    before it (the linear model holds in between the two)."""
    model = load_model(scene)
    require_foup(model, scene, "the amplitude sweep compares FOUP accelerations")
    amps = np.asarray(amplitudes_m, dtype=float)
    if amps.ndim != 1 or len(amps) < 2 or not np.all(np.isfinite(amps) & (amps > 0)) or np.any(np.diff(amps) <= 0):
        raise ValueError("amplitudes_m must be two or more increasing amplitudes > 0 [m]")
    dt = float(model.opt.timestep)
    unit = excitation_profile(duration_s, dt, 1.0, seed)
    sysd = control.sample_system(lumped_ss(lumped_parameters(model, "x", home_qpos(model))), dt, "zoh")
    t = np.arange(len(unit)) * dt
    y = np.asarray(control.forced_response(sysd[:, 0], t, unit).outputs, dtype=float)
    rows = list(sysd.output_labels)
    per_newton = float(np.max(np.abs(y[rows.index("x_hu")])))
    lumped_ratio = float(np.max(np.abs(y[rows.index("acc_foup")])) / per_newton)
    hu, fa, travel = twin_foup_peaks(model, np.outer(amps / per_newton, unit), progress=progress)
    twin = {"hand_unit_peak_m": hu.tolist(), "foup_peak_mps2": fa.tolist(), "ratio_per_s2": (fa / hu).tolist(),
            "clamp_travel_peak_m": travel.tolist()}
    ratio = np.array(twin["ratio_per_s2"])
    off = np.abs(ratio / ratio[0] - 1.0) > LINEAR_TOLERANCE
    first = int(np.argmax(off)) if off.any() else len(ratio)
    stop = read_stop(model, "x")
    return {"seed": seed, "duration_s": duration_s, "force_per_lumped_metre_n": 1.0 / per_newton,
            "amplitudes_m": amps.tolist(), "lumped_ratio_per_s2": lumped_ratio, "twin": twin,
            "clamp_gap_m": None if stop is None else stop.gap_m, "linear_tolerance": LINEAR_TOLERANCE,
            "onset_hand_unit_m": float(twin["hand_unit_peak_m"][first]) if off.any() else None,
            "linear_up_to_hand_unit_m": float(twin["hand_unit_peak_m"][first - 1]) if first > 0 else None}


def amplitude_figure(sweep: dict, title: str):
    """FOUP peak per hand-unit peak against hand-unit peak, twin and lumped model, with the clamp's gap and
    the onset marked."""
    plt = pyplot()
    tw = sweep["twin"]
    hu = np.array(tw["hand_unit_peak_m"]) * 1e6
    fig, ax = plt.subplots(figsize=(8, 4.4))
    ax.loglog(hu, tw["ratio_per_s2"], "ro-", ms=4, label="MuJoCo twin")
    ax.loglog(hu, [sweep["lumped_ratio_per_s2"]] * len(hu), "b--", label="lumped model (unlimited clamp stroke)")
    if sweep["onset_hand_unit_m"] is not None:
        ax.axvline(sweep["onset_hand_unit_m"] * 1e6, color="0.4", ls=":",
                   label=f"twin leaves its small-amplitude ratio by {100 * sweep['linear_tolerance']:.0f} %: "
                         f"{sweep['onset_hand_unit_m'] * 1e6:.0f} um")
    ax.set_xlabel("hand-unit peak [um]")
    ax.set_ylabel("FOUP peak / hand-unit peak [1/s^2]")
    gap = sweep["clamp_gap_m"]
    ax.set_title(title + ("" if gap is None else f" (clamp gap {gap * 1e6:.0f} um)"), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def simulate_lumped(model: mujoco.MjModel, force_n: np.ndarray) -> np.ndarray:
    """Hand-unit displacement [m] of the lumped model (ZOH-discretized) driven by ``force_n``."""
    dt = float(model.opt.timestep)
    sysd = control.sample_system(lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[0, 0], dt, "zoh")
    t = np.arange(len(force_n)) * dt
    return np.asarray(control.forced_response(sysd, t, force_n).outputs, dtype=float).ravel()


def time_domain_comparison(scene: str, *, duration_s: float = 6.0, seed: int = 0, progress: bool = False) -> dict:
    """Twin vs lumped model under the same force at small and large amplitude, friction off and on (a progress
    line per case with ``progress``)."""
    model = load_model(scene)
    dt = float(model.opt.timestep)
    # amplitudes set by the lumped model's hand-unit peak: 100 um (the sweep regime) and 6 mm (cable
    # geometry, coil and magnet near their strokes), the latter once more with bearing friction
    # the lumped model is linear and frictionless: one response to the unit profile serves every case
    unit = excitation_profile(duration_s, dt, 1.0, seed)
    unit_lumped = simulate_lumped(model, unit)
    per_newton = np.max(np.abs(unit_lumped))
    cases = {"small_amplitude": (100e-6, False), "large_amplitude": (6e-3, False),
             "large_amplitude_friction": (6e-3, True)}
    out = {"dt_s": dt, "t": None, "cases": {}}
    with progress_bar(total=len(cases), desc="time-domain comparison", unit="case", enabled=progress) as bar:
        for friction in (False, True):  # the cases of one model stepped side by side
            group = [name for name, (_, fr) in cases.items() if fr == friction]
            peaks = [cases[name][0] / per_newton for name in group]
            twins, yaws = simulate_twin_yaw(load_model(scene, friction=friction), np.outer(peaks, unit))
            for name, peak, twin, yaw in zip(group, peaks, twins, yaws):
                lumped = unit_lumped * peak
                tail = slice(-max(1, len(twin) // 3), None)
                out["cases"][name] = {"force_peak_n": peak, "friction": friction, "nrmse": nrmse(twin, lumped),
                                      "twin_peak_m": float(np.max(np.abs(twin))),
                                      "lumped_peak_m": float(np.max(np.abs(lumped))),
                                      "twin_offset_m": float(np.mean(twin[tail]) - np.mean(lumped[tail])),
                                      "yaw_peak_rad": float(np.max(np.abs(yaw))), "yaw_hz": dominant_hz(yaw, dt),
                                      "twin": twin, "lumped": lumped, "yaw": yaw}
            bar.update(len(group))
    out["t"] = np.arange(len(unit)) * dt
    return out


def dominant_hz(x: np.ndarray, dt: float) -> float:
    """The frequency [Hz] of the largest line of ``x``'s spectrum (its mean left out); 0 for a constant."""
    spec = np.abs(np.fft.rfft(np.asarray(x, dtype=float) - np.mean(x)))
    return float(np.fft.rfftfreq(len(x), dt)[int(np.argmax(spec))]) if np.any(spec > 0) else 0.0


#: hand-unit yaw [rad] above which :func:`time_figure` explains it in its caption
YAW_CAPTION_RAD = 0.01


def time_domain_summary(td: dict) -> dict:
    """The per-case figures of :func:`time_domain_comparison` without the time series (for JSON)."""
    return {k: {kk: vv for kk, vv in c.items() if kk not in ("twin", "lumped", "yaw")}
            for k, c in td["cases"].items()}


def time_caption(td: dict) -> str:
    """What :func:`time_figure` shows, in words, from the comparison's own numbers."""
    cases = td["cases"]
    small = cases.get("small_amplitude")
    text = ("x_HU is the actuation VCA coil's encoder, as on the testbed; the lumped model has no rotation. "
            + (f"At small amplitude the twin follows it (NRMSE {small['nrmse']:.3f}). " if small else ""))
    if not cases:
        return text
    name, worst = max(cases.items(), key=lambda kv: kv[1]["yaw_peak_rad"])
    if worst["yaw_peak_rad"] > YAW_CAPTION_RAD:
        # what the figure shows, from this run; the cause (the stinger pumping the yaw mode, the coil drawn after
        # the stinger's end) is measured in docs/twin_vs_lumped.md
        text += (f"In '{name.replace('_', ' ')}' the hand unit yaws up to {worst['yaw_peak_rad'] * 1e3:.0f} mrad "
                 f"(mostly at {worst['yaw_hz']:.2f} Hz). The coil encoder, on the stinger's far end, reads a yaw as "
                 f"x; the twin's mean over the last third is {worst['twin_offset_m'] * 1e3:+.1f} mm from the lumped "
                 "model's, which has no yaw.")
    else:
        text += f"The hand unit's yaw stays below {YAW_CAPTION_RAD * 1e3:.0f} mrad in every case."
    return text


def bode_figure(fc: FrequencyComparison, title: str):
    plt = pyplot()

    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    ref_label = f"thesis eq {fc.eq} (gain-normalized)" if fc.eq is not None else "measured response"
    for h, label, style in ((fc.reference, ref_label, "k-" if fc.eq is not None else "k.-"),
                            (fc.lumped, "lumped model (Fig. 3-1)", "b--"), (fc.twin, "MuJoCo twin (mjd_transitionFD)", "r:")):
        ax_m.semilogx(fc.f_hz, 20 * np.log10(np.abs(h) * 1e6), style, label=label, lw=1.6)
        ax_p.semilogx(fc.f_hz, np.degrees(np.unwrap(np.angle(h))), style, lw=1.6)
    finish_bode(fig, ax_m, ax_p, title)
    return fig


def finish_bode(fig, ax_m, ax_p, title: str) -> None:
    """Labels, legend, grid and layout of a magnitude/phase pair in um/A (compare and sweep figures)."""
    ax_m.set_ylabel("|X / I|  [dB re 1 um/A]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.legend(loc="lower left", fontsize=8)
    ax_m.set_title(title)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()


def time_figure(td: dict, title: str):
    plt = pyplot()

    cases = td["cases"]
    fig, axes = plt.subplots(len(cases), 1, sharex=True, figsize=(9, 2.4 * len(cases)))
    for ax, (name, c) in zip(axes, cases.items()):
        ax.plot(td["t"], c["lumped"] * 1e6, "b-", lw=1.0, label="lumped model")
        ax.plot(td["t"], c["twin"] * 1e6, "r-", lw=0.8, alpha=0.8, label="MuJoCo twin")
        ax.set_ylabel("x_HU [um]")
        ax.set_title(f"{name.replace('_', ' ')}: force peak {c['force_peak_n']:.3g} N, NRMSE {c['nrmse']:.3f}, "
                     f"hand-unit yaw peak {c['yaw_peak_rad'] * 1e3:.1f} mrad", fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.text(0.01, 0.01, textwrap.fill(time_caption(td), 150), fontsize=7.5, va="bottom", ha="left")
    return fig
