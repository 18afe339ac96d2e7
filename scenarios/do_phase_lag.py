"""Disturbance observer phase lag (Figure 4-6, Table 4.1): observed vs actual disturbance, eqs 4.4-4.6."""
from __future__ import annotations

import sys

import numpy as np
from scipy import signal

from controllers.lumped_model import transfer_function_311
from controllers.observer import discretize, observer_tf
from sysid.linear_plant import LinearPlant
from twin import experiment
from twin.closed_loop import run
from twin.io import save_figure, write_json
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos
from twin.sensors import ENCODER_RESOLUTION_M

SCENE = "hand_unit_x"
Q_RAD_S = 150.0
#: Table 4.1: (omega [rad/s], theoretical lag [deg], measured lag [deg])
THESIS = [(296.5, 126.3, 126.9), (432.3, 141.7, -161.0)]


def lags(t: np.ndarray, actual: np.ndarray, observed: np.ndarray, n: int = 2) -> list[dict]:
    """Eqs 4.4-4.6 on the ``n`` largest peaks of the actual disturbance.

    ``t1`` a peak of the actual signal and ``t2`` the next one (omega = 2 pi / (t2 - t1)), ``t3`` the
    first observed peak after ``t1``: measured lag = omega (t3 - t1), theoretical = -angle(1/(j omega + q)^2).
    """
    # peaks that stand out (quantized encoder readings make the observed force fuzzy at 10 kHz)
    pk, _ = signal.find_peaks(actual, prominence=0.2 * np.max(np.abs(actual)))
    po, _ = signal.find_peaks(observed, prominence=0.2 * np.max(np.abs(actual)))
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


def main(argv: list[str] | None = None) -> int:
    args = experiment.scenario_parser(__doc__, gains=False).parse_args(argv)
    model, dist, out = experiment.start(args, SCENE, "do_phase_lag")
    dt = float(model.opt.timestep)
    open_loop = run(model, dist.current_a, None)
    x = np.round(open_loop.hand_unit[:, 0] / ENCODER_RESOLUTION_M) * ENCODER_RESOLUTION_M  # the encoder's view
    do = observer_tf(transfer_function_311(lumped_parameters(model, "x", home_qpos(model))), Q_RAD_S)
    continuous = LinearPlant(do, dt, ["x"], ["f"])  # the continuous observer, sampled by ZOH as a plant
    continuous.reset(1)
    f_cont = continuous.advance(x[None, :, None])[0, :, 0]
    f_disc = signal.sosfilt(discretize(do, dt, "tustin").sos, x)
    gear = float(model.actuator("disturbance_x").gear[0])
    actual = gear * dist.current_a[:, 0]  # the actuation VCA force [N]
    t = open_loop.t
    table = lags(t, actual, f_disc)
    res = experiment.results({"open_loop": open_loop}, "open_loop",
                             extra={"scene": SCENE, "disturbance": dist.source, "q_rad_s": Q_RAD_S,
                                    "phase_lag": table, "thesis_table_4_1": THESIS,
                                    "observer_nrmse": float(np.sqrt(np.mean((f_disc - actual) ** 2))
                                                            / np.sqrt(np.mean(actual**2)))})
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(t, actual, "k-", lw=1.0, label="actual disturbance force")
    ax.plot(t, f_cont, "r-", lw=0.8, label="observed, continuous D.O.")
    ax.plot(t, f_disc, "y--", lw=0.8, label="observed, discrete D.O. (Tustin, 10 kHz)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "do_phase_lag.png")
    write_json(out / "results.json", res)
    print(f"{'omega [rad/s]':>14} {'theoretical [deg]':>18} {'measured [deg]':>15}")
    for r in table:
        print(f"{r['omega_rad_s']:>14.1f} {r['theoretical_lag_deg']:>18.1f} {r['measured_lag_deg']:>15.1f}")
    print("thesis Table 4.1: 296.5 rad/s 126.3 / 126.9 deg; 432.3 rad/s 141.7 / -161 deg")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
