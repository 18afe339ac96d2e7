"""How late the disturbance observer sees the disturbance (Figure 4-6, Table 4.1, eqs 4.4-4.6).

The observer of eq 4.1's form (the scene's lumped X1/F inverted behind the low-pass ``Q = 1/(s + q)^2``,
``q`` = 150 rad/s) reads the encoder's view of the open-loop hand unit on ``hand_unit_x``; the force it
observes, continuous (sampled by ZOH as a plant) and discrete (Tustin at the loop's rate), is compared
with the actual actuation-VCA force. The lag is measured as the thesis does, peak to peak (:func:`lags`),
beside Q's theoretical lag and Table 4.1.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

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
#: share of the actual force's largest value a peak must stand out by (the quantized encoder readings make
#: the observed force fuzzy at 10 kHz)
PEAK_PROMINENCE = 0.2


@dataclass
class Result:
    """The open-loop run, the actual and observed disturbance force [N] on its time base [s], the lags
    (:func:`lags`) and ``results.json``'s content."""

    open_loop: Run
    t: np.ndarray
    actual_n: np.ndarray
    observed_continuous_n: np.ndarray
    observed_discrete_n: np.ndarray
    lags: list[dict]
    results: dict


def lags(t: np.ndarray, actual: np.ndarray, observed: np.ndarray, n: int = 2) -> list[dict]:
    """Eqs 4.4-4.6 on the ``n`` largest peaks of the actual disturbance.

    ``t1`` a peak of the actual signal and ``t2`` the next one (omega = 2 pi / (t2 - t1)), ``t3`` the
    first observed peak after ``t1``: measured lag = omega (t3 - t1), theoretical = -angle(1/(j omega + q)^2).
    """
    pk, _ = signal.find_peaks(actual, prominence=PEAK_PROMINENCE * np.max(np.abs(actual)))
    po, _ = signal.find_peaks(observed, prominence=PEAK_PROMINENCE * np.max(np.abs(actual)))
    out = []
    for i in sorted(range(len(pk) - 1), key=lambda j: -actual[pk[j]]):
        t1, t2 = t[pk[i]], t[pk[i + 1]]
        after = po[t[po] > t1]
        if len(after) == 0:
            continue
        t3 = t[after[0]]
        w = 2 * np.pi / (t2 - t1)
        out.append({"t1_s": float(t1), "t2_s": float(t2), "t3_s": float(t3), "omega_rad_s": float(w),
                    "theoretical_lag_deg": float(-np.degrees(np.angle(1 / (1j * w + Q_RAD_S) ** 2))),
                    "measured_lag_deg": float(np.degrees(w * (t3 - t1)))})
        if len(out) == n:
            break
    return out


def study(model: mujoco.MjModel, dist: Disturbance) -> Result:
    """Open loop on ``dist``; the observer, continuous and discrete (Tustin), on the encoder's reading of the
    hand unit; the lag of the discrete observer's force behind the actual one."""
    dt = float(model.opt.timestep)
    open_loop = run(model, dist.current_a, None)
    x = quantize_array(open_loop.hand_unit[:, 0], ENCODER_RESOLUTION_M)  # the encoder's view
    do = observer_tf(transfer_function_311(lumped_parameters(model, "x", home_qpos(model))), Q_RAD_S)
    continuous = LinearPlant(do, dt, ["x"], ["f"])  # the continuous observer, sampled by ZOH as a plant
    continuous.reset(1)
    f_cont = continuous.advance(x[None, :, None])[0, :, 0]
    f_disc = signal.sosfilt(discretize(do, dt, "tustin").sos, x)
    gear = float(model.actuator(names.disturbance("x")).gear[0])
    actual = gear * dist.current_a[:, 0]  # the actuation VCA force [N]
    t = open_loop.t
    table = lags(t, actual, f_disc)
    # no controller runs here: the open loop's peaks, and no reductions
    res = {"runs": {"open_loop": peaks(open_loop)}, "scene": SCENE, "disturbance": dist.source, "q_rad_s": Q_RAD_S,
           "phase_lag": table, "thesis_table_4_1": THESIS,
           "observer_nrmse": float(np.sqrt(np.mean((f_disc - actual) ** 2)) / np.sqrt(np.mean(actual**2))),
           "partial": False}
    return Result(open_loop, t, actual, f_cont, f_disc, table, res)


def save(result: Result, out: Path) -> None:
    """``do_phase_lag.png`` (:func:`figure`) and ``results.json`` into ``out``."""
    save_figure(figure(result), out / "do_phase_lag.png")
    write_results(out / "results.json", result.results)


def print_summary(result: Result) -> None:
    """The measured and theoretical lags, beside Table 4.1."""
    print(f"{'omega [rad/s]':>14} {'theoretical [deg]':>18} {'measured [deg]':>15}")
    for r in result.lags:
        print(f"{r['omega_rad_s']:>14.1f} {r['theoretical_lag_deg']:>18.1f} {r['measured_lag_deg']:>15.1f}")
    print("thesis Table 4.1: " + "; ".join(f"{w:g} rad/s {theory:g} / {measured:g} deg"
                                           for w, theory, measured in THESIS))


def figure(result: Result):
    """The actual disturbance force and the force the continuous and the discrete observers see."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 3.6))
    t = result.t
    ax.plot(t, result.actual_n, "k-", lw=1.0, label="actual disturbance force")
    ax.plot(t, result.observed_continuous_n, "r-", lw=0.8, label="observed, continuous D.O.")
    ax.plot(t, result.observed_discrete_n, "y--", lw=0.8, label="observed, discrete D.O. (Tustin, 10 kHz)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
