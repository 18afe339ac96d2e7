"""Hand-unit position sensor vs closed-loop performance (thesis future work 3): encoder vs photodiode.

The twin DOBC (:func:`twin.design.tuning.twin_dobc`) differentiates the measured hand-unit position twice (its
observer inverts the plant), so whatever the sensor adds to the position — an encoder's rounding, a
photodiode's noise — reaches the control current amplified by ~m s^2 / K_F up to the observer's Q corner,
and through the actuator the hand unit and the FOUP. Each grid point is one closed-loop run of the same
disturbance with a different :class:`twin.sensors.PositionSensor` on the hand unit (the moving-mass stroke
stays on its 1.25 um encoder, except the ``all ideal`` reference); the figures of merit:

- peaks and reductions vs open loop (the contract's signals);
- sensor noise in the loop: RMS of the control current and of the FOUP acceleration above ``hf_hz``
  (100 Hz: the disturbance response lies below ~30 Hz, so the band holds what the sensor injects, plus
  what friction's stick-slip makes with an ideal sensor), and the FOUP acceleration RMS in the quietest
  window of the open-loop run;
- the measurement error in the loop (reading - true position, filter lag included) and the sensor's own
  noise RMS (analytic: q/sqrt(12) for a quantizer, density * sqrt(NEB) for the photodiode).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy import signal

from controllers.constants import ENCODER_RESOLUTION_M, LOOP_DT_S
from controllers.dobc import state_space
from sysid.progress import progress_bar
from twin.closed_loop import Run, run
from twin.design.tuning import twin_dobc
from twin.disturbance import Disturbance
from twin.errors import DivergenceError, InputError
from twin.io import pyplot, save_figure, write_results
from twin.metrics import change_pct, peaks, reductions, results
from twin.sensors import PositionSensor

#: the scene of the study (both axes disturbed)
SCENE = "foup_xy"
#: band above which the loop's signals count as sensor noise [Hz]
HF_HZ = 100.0
#: length of the quiet window [s]
QUIET_S = 0.25
#: Welch segment for the current spectra [samples] (1.2 Hz resolution at 10 kHz)
WELCH_SAMPLES = 8192

#: default grid (class docstring of :class:`twin.sensors.PositionSensor` for the photodiode values)
ENCODERS_M = (0.1e-6, ENCODER_RESOLUTION_M, 5e-6, 20e-6)
QPD_DENSITIES_M_RTHZ = (1e-9, 10e-9, 100e-9)
QPD_BANDWIDTHS_HZ = (1000.0, 5000.0)


@dataclass
class Result:
    """The runs (``open_loop`` and each sensor's that did not diverge), each sensor's figures of merit
    (:func:`figures_of_merit`), the control-current spectra (:func:`current_psd`), the quiet window of the
    open-loop run, and ``results.json``'s content."""

    axes: str
    runs: dict[str, Run]
    rows: dict[str, dict]
    psd: dict[str, tuple[np.ndarray, np.ndarray]]
    quiet: slice
    open_loop_peaks: dict
    results: dict


def grid(encoders_m=ENCODERS_M, densities_m_rthz=QPD_DENSITIES_M_RTHZ, bandwidths_hz=QPD_BANDWIDTHS_HZ,
         orders=(1,), seed: int = 0, dt: float = LOOP_DT_S) -> dict[str, tuple[PositionSensor, bool]]:
    """The study's sensors: run name -> (hand-unit sensor, stroke encoder on).

    ``dobc`` is the thesis' 1.25 um encoder (the main controller's run, bit-identical to the other
    scenarios); ``dobc_ideal`` an exact hand-unit reading; ``dobc_all_ideal`` exact stroke too. Bad values
    raise ``InputError`` (photodiode corners at or above the loop's Nyquist are accepted: the analog front
    end runs ahead of the sampler, see :class:`twin.sensors.PositionSensor`).
    """
    out: dict[str, tuple[PositionSensor, bool]] = {"dobc_all_ideal": (PositionSensor("ideal, stroke ideal too"), False),
                                                   "dobc_ideal": (PositionSensor.ideal(), True)}
    try:
        # 1.25 um given in um reads 1.2499999999999999e-06 m: the main controller's encoder, not a second one
        given = {ENCODER_RESOLUTION_M if np.isclose(q, ENCODER_RESOLUTION_M, rtol=1e-9, atol=0.0) else q
                 for q in encoders_m}
        for q in sorted(given | {ENCODER_RESOLUTION_M}):
            name = "dobc" if q == ENCODER_RESOLUTION_M else f"dobc_encoder_{q * 1e6:g}um".replace(".", "p")
            out[name] = (PositionSensor.encoder(q), True)
        for order in orders:
            for bw in bandwidths_hz:
                for e in densities_m_rthz:
                    name = f"dobc_qpd_{e * 1e9:g}nm_{bw / 1e3:g}khz".replace(".", "p") + ("" if order == 1 else f"_o{order}")
                    sensor = PositionSensor.quadrant_photodiode(e, bw, order=order, seed=seed)
                    sensor.sos(dt)  # the filter discretizes at the loop step
                    out[name] = (sensor, True)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    return out


def hf_rms(x: np.ndarray, dt: float, f_hz: float = HF_HZ) -> np.ndarray:
    """RMS per column of ``x`` above ``f_hz`` (4th-order Butterworth high-pass, zero phase)."""
    sos = signal.butter(4, f_hz, "highpass", fs=1.0 / dt, output="sos")
    return np.sqrt(np.mean(signal.sosfiltfilt(sos, x, axis=0) ** 2, axis=0))


def law_gain(ctl, f_hz: np.ndarray, dt: float) -> np.ndarray:
    """``|G(f)|`` [A/m]: the controller's linear law from the hand-unit reading to its current (one axis;
    saturation and stroke governor left out, :func:`controllers.dobc.state_space`)."""
    a, b, c, d = state_space(ctl)
    eye = np.eye(len(a))
    z = np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * dt)
    return np.array([abs((c @ np.linalg.solve(zk * eye - a, b[:, 0]))[0] + d[0, 0]) for zk in z])


def predicted_current_hf_rms(ctl, sensor: PositionSensor, dt: float, f_hz: float = HF_HZ) -> float:
    """The control current's RMS above ``f_hz`` that ``sensor``'s error alone makes [A]: its PSD
    (:meth:`twin.sensors.PositionSensor.error_psd`) through ``|G|^2`` and the zero-phase high-pass of
    :func:`hf_rms` (``|H|^4``), integrated to Nyquist. Open-loop estimate: the plant's answer to that current
    is left out (|G P| ~ 0.14 at 100 Hz, falling as 1/f^2)."""
    f = np.linspace(f_hz / 4, 0.5 / dt, 4000)
    hp = np.abs(signal.sosfreqz(signal.butter(4, f_hz, "highpass", fs=1.0 / dt, output="sos"), worN=f, fs=1.0 / dt)[1])
    return float(np.sqrt(np.trapezoid(sensor.error_psd(f, dt) * law_gain(ctl, f, dt) ** 2 * hp ** 4, f)))


def quiet_window(foup_acc_open: np.ndarray, dt: float, length_s: float = QUIET_S) -> slice:
    """The ``length_s`` window (stepped by a quarter of it) where the open-loop FOUP acceleration has the
    smallest RMS over the axes."""
    w = int(round(length_s / dt))
    starts = range(0, len(foup_acc_open) - w + 1, max(1, w // 4))
    best = min(starts, key=lambda s: float(np.mean(foup_acc_open[s:s + w] ** 2)))
    return slice(best, best + w)


def figures_of_merit(r, open_peaks: dict, quiet: slice, sensor: PositionSensor, dt: float, ctl=None) -> dict:
    """One run's numbers (SI; see the module docstring); ``ctl`` (the run's controller) adds the predicted
    current noise (:func:`predicted_current_hf_rms`)."""
    pk = peaks(r)
    err = r.extra["measured_hand_unit"] - r.hand_unit
    row = {"sensor": sensor.name, "quantum_m": sensor.quantum_m, "noise_density_m_rthz": sensor.noise_density_m_rthz,
           "bandwidth_hz": sensor.bandwidth_hz if sensor.filtered else None, "order": sensor.order,
           "sensor_noise_rms_m": float(np.hypot(sensor.noise_rms_m(), sensor.quantum_m / np.sqrt(12.0))),
           "peaks": pk,
           "reductions": reductions(open_peaks, pk),
           "end_stop_hits": r.end_stop_hits, "saturation_fraction": r.saturation_fraction,
           "peak_over_range": (float(np.max(np.abs(r.hand_unit)) / sensor.range_m) if np.isfinite(sensor.range_m)
                               else None)}
    cur_hf, acc_hf = hf_rms(r.control_current, dt), hf_rms(r.foup_acc, dt)
    hu_acc_hf = hf_rms(np.diff(r.hand_unit, 2, axis=0) / dt ** 2, dt)  # true hand-unit acceleration
    if ctl is not None:
        row["current_hf_rms_predicted_a"] = predicted_current_hf_rms(ctl, sensor, dt)
    acc_quiet = np.sqrt(np.mean(r.foup_acc[quiet] ** 2, axis=0))
    for i, a in enumerate(r.axes):
        row[f"measurement_error_rms_m_{a}"] = float(np.sqrt(np.mean(err[:, i] ** 2)))
        row[f"current_hf_rms_a_{a}"] = float(cur_hf[i])
        row[f"foup_acc_hf_rms_mps2_{a}"] = float(acc_hf[i])
        row[f"hand_unit_acc_hf_rms_mps2_{a}"] = float(hu_acc_hf[i])
        row[f"foup_acc_quiet_rms_mps2_{a}"] = float(acc_quiet[i])
    return row


def current_psd(r, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD of the control current per axis: ``f`` [Hz], ``(nf, n_axes)`` [A^2/Hz]."""
    f, p = signal.welch(r.control_current, fs=1.0 / dt, nperseg=min(WELCH_SAMPLES, len(r.control_current)), axis=0)
    return f, p


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, sensors: dict, *, noise_seed: int = 0,
          progress: bool = True) -> Result:
    """Open loop, then the twin DOBC with each sensor of ``sensors`` (:func:`grid`) on ``dist``.

    A sensor whose loop diverges gets ``{"sensor": ..., "diverged": message}`` and the study goes on. After
    each run ``out / "results.json"`` holds the peaks and rows so far, marked partial. ``noise_seed`` (the
    photodiodes' noise seed, set in :func:`grid`) is recorded in the results.
    """
    axes, current_a = dist.axes, dist.current_a
    info = {"scene": SCENE, "disturbance": dist.source, "noise_seed": noise_seed, "hf_hz": HF_HZ}
    dt = float(model.opt.timestep)
    runs = {"open_loop": run(model, current_a, None, axes=axes)}
    open_peaks = peaks(runs["open_loop"])
    quiet = quiet_window(runs["open_loop"].foup_acc, dt)
    rows, psd = {}, {}
    for name, (sensor, stroke_encoder) in progress_bar(sensors.items(), desc="sensor_models", enabled=progress):
        ctl = twin_dobc(model, axes)
        try:
            r = run(model, current_a, ctl, axes=axes, quantize=stroke_encoder,
                    sensor=None if name == "dobc" else sensor)
        except DivergenceError as exc:
            rows[name] = {"sensor": sensor.name, "diverged": str(exc)}
        else:
            runs[name] = r
            rows[name] = figures_of_merit(r, open_peaks, quiet, sensor, dt, ctl)
            psd[name] = current_psd(r, dt)
        write_results(out / "results.json", {"runs": {k: peaks(v) for k, v in runs.items()}, **info, "sensors": rows,
                                          "partial": True})
    _excess_over_ideal(rows, axes)
    info["quiet_window_s"] = [quiet.start * dt, quiet.stop * dt]
    res = results(runs, "dobc", extra={**info, "sensors": rows})
    return Result(axes, runs, rows, psd, quiet, open_peaks, res)


def _excess_over_ideal(rows: dict, axes: str) -> None:
    """Add ``current_hf_rms_excess_a_<axis>``: the part of the current above ``HF_HZ`` the hand-unit
    sensor adds to the ideal sensor's run, ``sqrt(I^2 - I_ideal^2)`` (uncorrelated parts add in power) —
    what :func:`predicted_current_hf_rms` predicts."""
    ideal = rows.get("dobc_ideal")
    if ideal is None or "diverged" in ideal:
        return
    for r in rows.values():
        if "diverged" not in r:
            for a in axes:
                d = r[f"current_hf_rms_a_{a}"] ** 2 - ideal[f"current_hf_rms_a_{a}"] ** 2
                r[f"current_hf_rms_excess_a_{a}"] = float(np.sqrt(max(d, 0.0)))


def save(result: Result, out: Path) -> None:
    """``results.json``, ``sensor_models.png`` (:func:`figure_summary`) and ``sensor_models_current_psd.png``
    (:func:`figure_psd`) into ``out``."""
    write_results(out / "results.json", result.results)
    res = result.results
    save_figure(figure_summary(result.rows, result.axes, title=f"sensor_models on {res['scene']}: {res['disturbance']}"),
                out / "sensor_models.png")
    save_figure(figure_psd(result.psd, result.rows, result.axes), out / "sensor_models_current_psd.png")


def print_summary(result: Result) -> None:
    """One line per sensor (:func:`table`)."""
    print(table(result.rows, result.axes))


def table(rows: dict, axes: str) -> str:
    """The printed summary: one line per sensor; ``chg``: a peak's change vs open loop [%] (negative: smaller)."""
    head = (f"{'sensor':<30} {'noise':>8} " + " ".join(f"{'chg HU' + a:>7} {'chg FP' + a:>7}" for a in axes)
            + " " + " ".join(f"{'I>100' + a:>8}" for a in axes) + f" {'excess':>7} {'pred.':>6} "
            + " ".join(f"{'aHU>100' + a:>9}" for a in axes) + " " + " ".join(f"{'aFP>100' + a:>9}" for a in axes)
            + f" {'hits':>4}")
    lines = [head, " " * 31 + f"{'[um]':>8} " + " ".join(f"{'[%]':>7} {'[%]':>7}" for _ in axes) + " "
             + " ".join(f"{'[mA]':>8}" for _ in axes) + f" {'x [mA]':>7} {'[mA]':>6} " + " ".join(f"{'[m/s2]':>9}" for _ in axes)
             + " " + " ".join(f"{'[m/s2]':>9}" for _ in axes)]
    for name, r in rows.items():
        if "diverged" in r:
            lines.append(f"{r['sensor']:<30} diverged: {r['diverged']}")
            continue
        red = r["reductions"]
        lines.append(f"{r['sensor']:<30} {r['sensor_noise_rms_m'] * 1e6:>8.3f} "
                     + " ".join(f"{change_pct(red[f'hand_unit_{a}']):>+7.1f} {change_pct(red[f'foup_acc_{a}']):>+7.1f}"
                                for a in axes)
                     + " " + " ".join(f"{1e3 * r[f'current_hf_rms_a_{a}']:>8.2f}" for a in axes)
                     + f" {1e3 * r.get(f'current_hf_rms_excess_a_{axes[0]}', np.nan):>7.2f}"
                     + f" {1e3 * r.get('current_hf_rms_predicted_a', np.nan):>6.2f} "
                     + " ".join(f"{r[f'hand_unit_acc_hf_rms_mps2_{a}']:>9.4f}" for a in axes)
                     + " " + " ".join(f"{r[f'foup_acc_hf_rms_mps2_{a}']:>9.5f}" for a in axes)
                     + f" {r['end_stop_hits']:>4d}")
    return "\n".join(lines)


def figure_summary(rows: dict, axes: str, title: str | None = None):
    """Per sensor, side by side: the peak changes vs open loop, the control current and the FOUP acceleration
    above 100 Hz; under ``title`` (the scene and its disturbance)."""
    plt = pyplot()

    ok = {k: r for k, r in rows.items() if "diverged" not in r}
    labels = [r["sensor"] for r in ok.values()]
    y = np.arange(len(ok))
    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(15, 0.32 * len(ok) + 2.0), sharey=True)
    sigs = [f"{s}_{a}" for a in axes for s in ("hand_unit", "foup_acc")]
    h = 0.8 / len(sigs)
    for j, s in enumerate(sigs):
        ax0.barh(y + (j - (len(sigs) - 1) / 2) * h, [change_pct(r["reductions"][s]) for r in ok.values()], h,
                 label=s.replace("_", " "))
    ax0.set_xlabel("peak change vs open loop [%] (negative: smaller)")
    ax0.legend(fontsize=7)
    for j, a in enumerate(axes):
        ax1.barh(y + (j - 0.5) * 0.4, [1e3 * r[f"current_hf_rms_a_{a}"] for r in ok.values()], 0.4, label=a)
        ax2.barh(y + (j - 0.5) * 0.4, [r[f"foup_acc_hf_rms_mps2_{a}"] for r in ok.values()], 0.4, label=a)
    pred = np.array([1e3 * r.get("current_hf_rms_predicted_a", np.nan) for r in ok.values()])
    pred[~(pred > 0)] = np.nan
    ax1.plot(pred, y, "k|", ms=12, mew=2, label="predicted: sensor error x linear law")
    ax1.set_xscale("log")
    ax1.set_xlabel("control current RMS above 100 Hz [mA]")
    ax2.set_xscale("log")
    ax2.set_xlabel("FOUP acceleration RMS above 100 Hz [m/s^2]")
    ax1.legend(fontsize=7)
    ax0.set_yticks(y, labels, fontsize=7)
    ax0.invert_yaxis()
    for ax in (ax0, ax1, ax2):
        ax.grid(True, axis="x", alpha=0.3, which="both")
    if title is not None:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def figure_psd(psd: dict, rows: dict, axes: str):
    """Control-current spectrum per sensor, one panel per axis."""
    plt = pyplot()

    fig, grid_ = plt.subplots(1, len(axes), figsize=(7 * len(axes), 4.5), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for i, a in enumerate(axes):
        ax = grid_[0, i]
        for j, (name, (f, p)) in enumerate(psd.items()):
            ax.loglog(f[1:], np.sqrt(p[1:, i]), lw=0.8, color=cmap(j % 10), ls="--" if "qpd" in name else "-",
                      label=rows[name]["sensor"])
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"control current {a} [A/sqrt(Hz)]")
        ax.grid(True, which="both", alpha=0.3)
    grid_[0, 0].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig
