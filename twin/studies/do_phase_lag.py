"""How late the disturbance observer sees the disturbance (Figure 4-6, Table 4.1, eqs 4.4-4.6).

The observer of eq 4.1's form (the scene's lumped X1/F inverted behind the low-pass ``Q = 1/(s + q)^2``,
``q`` = 150 rad/s) reads the encoder's view of the open-loop hand unit on ``hand_unit_x``; the force it
observes, continuous (sampled by ZOH as a plant) and discrete (Tustin at the loop's rate), is compared
with the actual actuation-VCA force. The lag is measured as the thesis does, peak to peak (:func:`lags`),
beside Q's theoretical lag, the same method on the actual force through Q alone (:func:`q_filtered`: what the
method reads of Q's lag on this signal) and Table 4.1, and on steady sines at Table 4.1's frequencies
(:func:`sine_lags`), where the method (eq 4.6) reads the phase lag of eq 4.5.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import mujoco
import numpy as np
from scipy import signal

from controllers.constants import ENCODER_RESOLUTION_M, OBSERVER_Q_HAND_UNIT_RAD_S, TABLE_4_1
from controllers.lumped_model import transfer_function_311
from controllers.observer import discretize, observer_tf
from sysid.linear_plant import LinearPlant
from twin import names
from twin.closed_loop import Run, run
from twin.disturbance import Disturbance
from twin.io import pyplot, save_figure, write_results
from twin.metrics import peaks
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos
from twin.sensors import quantize_array

SCENE = "hand_unit_x"
#: corner of the observer's Q [rad/s] (eq 4.1)
Q_RAD_S = OBSERVER_Q_HAND_UNIT_RAD_S
#: Table 4.1: (omega [rad/s], theoretical lag [deg], measured lag [deg])
THESIS = TABLE_4_1
#: share of its signal's largest value a peak must stand out by (the quantized encoder readings make the
#: observed force fuzzy at 10 kHz)
PEAK_PROMINENCE = 0.2
#: the steady sines at Table 4.1's frequencies: length [s] and actuation-VCA current amplitudes [A] (the hand
#: unit moves ~57 / ~35 um, 45 / 28 encoder counts)
SINE_DURATION_S = 1.5
SINE_CURRENT_A = (2.0, 3.0)


@dataclass
class Result:
    """The open-loop run, the actual and observed disturbance force [N] on its time base [s], the lags on the
    disturbance (:func:`lags`) and on Table 4.1's sines (:func:`sine_lags`), and ``results.json``'s content."""

    open_loop: Run
    t: np.ndarray
    actual_n: np.ndarray
    observed_continuous_n: np.ndarray
    observed_discrete_n: np.ndarray
    lags: list[dict]
    sines: list[dict]
    results: dict


def lags(t: np.ndarray, actual: np.ndarray, observed: np.ndarray, n: int = 2,
         reference: np.ndarray | None = None) -> list[dict]:
    """Eqs 4.4-4.6 on the ``n`` largest peaks of the actual disturbance.

    ``t1`` a peak of the actual signal and ``t2`` the next one (omega = 2 pi / (t2 - t1)), ``t3`` the
    first observed peak after ``t1``: measured lag = omega (t3 - t1), theoretical = -angle(1/(j omega + q)^2).
    Peaks count where they stand out by :data:`PEAK_PROMINENCE` of their own signal's largest value. With
    ``reference`` (the actual force through ``Q`` alone), each row also has ``q_filtered_lag_deg``: the same
    method on it, what Q's lag reads as on this signal.
    """
    def peaks_of(x):
        return signal.find_peaks(x, prominence=PEAK_PROMINENCE * np.max(np.abs(x)))[0]

    pk, po = peaks_of(actual), peaks_of(observed)
    pr = None if reference is None else peaks_of(reference)
    out = []
    for i in sorted(range(len(pk) - 1), key=lambda j: -actual[pk[j]]):
        t1, t2 = t[pk[i]], t[pk[i + 1]]
        after = po[t[po] > t1]
        if len(after) == 0:
            continue
        t3 = t[after[0]]
        w = 2 * np.pi / (t2 - t1)
        row = {"t1_s": float(t1), "t2_s": float(t2), "t3_s": float(t3), "omega_rad_s": float(w),
               "theoretical_lag_deg": float(-np.degrees(np.angle(1 / (1j * w + Q_RAD_S) ** 2))),
               "measured_lag_deg": float(np.degrees(w * (t3 - t1)))}
        if pr is not None:
            ref_after = pr[t[pr] > t1]
            row["q_filtered_lag_deg"] = float(np.degrees(w * (t[ref_after[0]] - t1))) if len(ref_after) else None
        out.append(row)
        if len(out) == n:
            break
    return out


def observer(model: mujoco.MjModel) -> control.TransferFunction:
    """Eq 4.1's recipe on ``model``: its lumped X1/F inverted behind ``Q`` at :data:`Q_RAD_S` [N per m]."""
    return observer_tf(transfer_function_311(lumped_parameters(model, "x", home_qpos(model))), Q_RAD_S)


def q_filtered(force_n: np.ndarray, dt: float) -> np.ndarray:
    """``force_n`` through the observer's low-pass ``Q = q^2 / (s + q)^2`` alone (Tustin at ``dt``, as the
    observer is sampled): the observed force of an exact observer."""
    s = control.tf("s")
    return signal.sosfilt(discretize((Q_RAD_S / (s + Q_RAD_S)) ** 2, dt, "tustin").sos, force_n)


def sine_lags(model: mujoco.MjModel, observer_sos: np.ndarray, *, duration_s: float = SINE_DURATION_S) -> list[dict]:
    """Table 4.1's frequencies as steady sines: the actuation VCA driven at each ``omega`` (amplitude ramped up
    over ``duration_s``, so the largest peaks come last, after Q's transient), the encoder's view of the hand
    unit through the discrete observer, and the lag at the two largest peaks (:func:`lags`). On a sine the
    method (eq 4.6) reads the phase lag eq 4.5 gives."""
    dt = float(model.opt.timestep)
    gear = float(model.actuator(names.disturbance("x")).gear[0])
    t = np.arange(int(round(duration_s / dt))) * dt
    rows = []
    for (w, _, measured_thesis), amp in zip(THESIS, SINE_CURRENT_A):
        cur = amp * (t / t[-1]) * np.sin(w * t)
        x = quantize_array(run(model, cur[:, None], None).hand_unit[:, 0], ENCODER_RESOLUTION_M)
        got = lags(t, gear * cur, signal.sosfilt(observer_sos, x), n=2)
        rows.append({"thesis_omega_rad_s": w, "thesis_measured_lag_deg": measured_thesis, "lags": got})
    return rows


def study(model: mujoco.MjModel, dist: Disturbance) -> Result:
    """Open loop on ``dist``; the observer, continuous and discrete (Tustin), on the encoder's reading of the
    hand unit; the lag of the discrete observer's force behind the actual one."""
    dt = float(model.opt.timestep)
    open_loop = run(model, dist.current_a, None)
    x = quantize_array(open_loop.hand_unit[:, 0], ENCODER_RESOLUTION_M)  # the encoder's view
    do = observer(model)
    do_sos = discretize(do, dt, "tustin").sos
    continuous = LinearPlant(do, dt, ["x"], ["f"])  # the continuous observer, sampled by ZOH as a plant
    continuous.reset(1)
    f_cont = continuous.advance(x[None, :, None])[0, :, 0]
    f_disc = signal.sosfilt(do_sos, x)
    gear = float(model.actuator(names.disturbance("x")).gear[0])
    actual = gear * dist.current_a[:, 0]  # the actuation VCA force [N]
    t = open_loop.t
    table = lags(t, actual, f_disc, reference=q_filtered(actual, dt))
    sines = sine_lags(model, do_sos)
    # no controller runs here: the open loop's peaks, and no reductions
    res = {"runs": {"open_loop": peaks(open_loop)}, "scene": SCENE, "disturbance": dist.source, "q_rad_s": Q_RAD_S,
           "phase_lag": table, "table_4_1_sines": sines, "thesis_table_4_1": THESIS,
           "observer_nrmse": float(np.sqrt(np.mean((f_disc - actual) ** 2)) / np.sqrt(np.mean(actual**2))),
           "partial": False}
    return Result(open_loop, t, actual, f_cont, f_disc, table, sines, res)


def save(result: Result, out: Path) -> None:
    """``do_phase_lag.png`` (:func:`figure`) and ``results.json`` into ``out``."""
    save_figure(figure(result), out / "do_phase_lag.png")
    write_results(out / "results.json", result.results)


def print_summary(result: Result) -> None:
    """The measured and theoretical lags, beside Table 4.1."""
    print(f"{'on':<24} {'omega [rad/s]':>14} {'theoretical [deg]':>18} {'measured [deg]':>15} "
          f"{'Q alone, same method [deg]':>27}")
    for r in result.lags:
        ref = r.get("q_filtered_lag_deg")
        print(f"{'the disturbance':<24} {r['omega_rad_s']:>14.1f} {r['theoretical_lag_deg']:>18.1f} "
              f"{r['measured_lag_deg']:>15.1f} {'n/a' if ref is None else f'{ref:.1f}':>27}")
    for s in result.sines:
        for r in s["lags"][:1]:
            print(f"{'a sine, thesis ' + format(s['thesis_omega_rad_s'], 'g'):<24} {r['omega_rad_s']:>14.1f} "
                  f"{r['theoretical_lag_deg']:>18.1f} {r['measured_lag_deg']:>15.1f}")
    print("thesis Table 4.1: " + "; ".join(f"{w:g} rad/s {theory:g} / {measured:g} deg"
                                           for w, theory, measured in THESIS))


def figure(result: Result):
    """The actual disturbance force and the force the continuous and the discrete observers see; below, as Figure
    4-6 zooms in, each peak the lag is read at, with its t1, t2 (actual force) and t3 (observed) marked."""
    plt = pyplot()
    n = max(len(result.lags), 1)
    fig = plt.figure(figsize=(10, 6.2))
    grid = fig.add_gridspec(2, n, height_ratios=[3, 2])
    ax = fig.add_subplot(grid[0, :])
    t = result.t
    traces = ((result.actual_n, "k-", 1.0, "actual disturbance force"),
              (result.observed_continuous_n, "r-", 0.8, "observed, continuous D.O."),
              (result.observed_discrete_n, "y--", 0.8, "observed, discrete D.O. (Tustin, 10 kHz)"))
    for series, style, lw, label in traces:
        ax.plot(t, series, style, lw=lw, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, frameon=False)
    ax.grid(True, alpha=0.3)
    for k, row in enumerate(result.lags):
        lo, hi = row["t1_s"] - 0.4 * (row["t2_s"] - row["t1_s"]), row["t2_s"] + 0.4 * (row["t2_s"] - row["t1_s"])
        ax.axvspan(lo, hi, color="b", alpha=0.1)
        zoom = fig.add_subplot(grid[1, k])
        keep = (t >= lo) & (t <= hi)
        for series, style, lw, _ in traces:
            zoom.plot(t[keep], series[keep], style, lw=lw)
        for key, series, marker in (("t1_s", result.actual_n, "kv"), ("t2_s", result.actual_n, "kv"),
                                    ("t3_s", result.observed_discrete_n, "rv")):
            at = int(np.argmin(np.abs(t - row[key])))
            zoom.plot(t[at], series[at], marker, ms=6)
            zoom.annotate(key[:2], (t[at], series[at]), textcoords="offset points", xytext=(0, 6), ha="center",
                          fontsize=8)
        zoom.set_title(f"peak {k + 1}: {row['omega_rad_s']:.1f} rad/s, lag {row['measured_lag_deg']:.1f} deg "
                       f"(eq 4.6)", fontsize=9)
        zoom.set_xlabel("time [s]")
        zoom.grid(True, alpha=0.3)
    fig.suptitle(f"do_phase_lag on {SCENE}: {result.results['disturbance']}", fontsize=10)
    fig.tight_layout()
    return fig
