"""What ``foup_xy_advanced`` reports: how well the Kalman filter sees the FOUP, and the runs side by side."""
from __future__ import annotations

from dataclasses import asdict

import numpy as np


def estimate_accuracy(run, estimate: np.ndarray) -> dict:
    """The filter's FOUP acceleration against the twin's, per axis: RMS error, its ratio to the signal's
    RMS, correlation, and the two peaks [m/s^2]. Row k of ``estimate`` predicts the state after step k - 1
    (the loop's one-sample delay), so it is compared with the twin's log row k - 1."""
    true = run.foup_acc[:-1]
    est = np.asarray(estimate)[1:len(run.foup_acc)]
    out = {}
    for i, a in enumerate(run.axes):
        err = est[:, i] - true[:, i]
        rms = float(np.sqrt(np.mean(true[:, i] ** 2)))
        out[a] = {"rms_error_mps2": float(np.sqrt(np.mean(err ** 2))), "signal_rms_mps2": rms,
                  "relative_rms_error": float(np.sqrt(np.mean(err ** 2)) / rms),
                  "correlation": float(np.corrcoef(est[:, i], true[:, i])[0, 1]),
                  "peak_true_mps2": float(np.max(np.abs(true[:, i]))),
                  "peak_estimate_mps2": float(np.max(np.abs(est[:, i])))}
    return out


def describe(ctl) -> dict:
    """The LQG's settings for results.json."""
    return {"weights": asdict(ctl.design.weights), "states": int(ctl.design.F.shape[0]),
            "sensors": ["hand_unit_pos (encoder)", "moving_mass_pos (encoder)", "hand_unit_acc (accelerometer)"]}


def print_summary(res: dict) -> None:
    runs = res["runs"]
    print(f"{'signal':<14}" + "".join(f"{k:>12}" for k in runs))
    for sig in runs["open_loop"]:
        if sig.startswith("moving"):
            continue
        scale = 1e6 if sig.startswith("hand_unit") else 1.0
        print(f"{sig:<14}" + "".join(f"{scale * runs[k][sig]:>12.3f}" for k in runs))
    for a, k in res["kalman_foup_estimate"].items():
        print(f"Kalman FOUP estimate {a}: RMS error {100 * k['relative_rms_error']:.1f} % of the signal, "
              f"correlation {k['correlation']:.4f}")
    if "bound" in res:
        for a in "xy":
            e = res["bound"].get(f"foup_acc_{a}")
            if e:
                print(f"bound foup_acc_{a}: {e['peak']:.4f} m/s^2; " + ", ".join(
                    f"{k} {v['peak']:.3f}" for k, v in e["controllers"].items() if k != "open_loop"))
    m = res["metrics"]
    print(f"{res['main_controller']}: FOUP reduction " + " / ".join(
        f"{100 * m[f'foup_acc_{a}']['reduction']:.1f} %" for a in "xy" if f"foup_acc_{a}" in m)
        + f", end-stop hits {m['end_stop_hits']}, saturated {100 * m['saturation_fraction']:.1f} % of samples")


def figure(runs: dict, estimate: np.ndarray):
    """Per axis: the FOUP acceleration open loop / DOBC / LQG / shaped DOBC, and the Kalman estimate over the
    twin's."""
    plt = pyplot()

    axes = runs["open_loop"].axes
    fig, grid = plt.subplots(len(axes), 2, figsize=(11, 3.0 * len(axes)), squeeze=False)
    lq = runs["lqg"]
    for i, a in enumerate(axes):
        for name, style in (("open_loop", "k-"), ("dobc", "r-"), ("lqg", "b-"), ("shaped_dobc", "g-")):
            if name not in runs:
                continue
            r = runs[name]
            grid[i, 0].plot(r.t, r.foup_acc[:, i], style, lw=0.7, label=name.replace("_", " "))
        grid[i, 1].plot(lq.t[:-1], lq.foup_acc[:-1, i], "k-", lw=0.8, label="twin (LQG run)")
        grid[i, 1].plot(lq.t[:-1], estimate[1:len(lq.t), i], "c--", lw=0.8, label="Kalman estimate")
        grid[i, 0].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        grid[i, 1].set_ylabel(f"a_FOUP,{a} [m/s^2]")
    return finish_time_grid(fig, grid)
