"""Beyond the thesis on ``scene_foup_xy``: the shaped DOBC and a Kalman filter's view of the FOUP.

The shaped DOBC (:func:`twin.design.tuning.twin_shaped_dobc`, an LP-trained cancellation filter,
:mod:`twin.design.shaping`) is the main controller; beside it the twin DOBC and an LQG whose Kalman filter
estimates the FOUP's acceleration from the allowed sensors only (hand-unit and magnet encoders, hand-unit
accelerometer; thesis future work 5), optionally against the non-causal LP bound
(:mod:`twin.studies.optimal_bound`). Reported: every run's peaks and how well the filter sees the FOUP.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.shaped_dobc import CancellationFilter
from twin import names
from twin.actuator import scene_actuator
from twin.closed_loop import Run, run
from twin.design.tuning import twin_dobc, twin_lqg, twin_shaped_dobc
from twin.disturbance import Disturbance
from twin.io import finish_time_grid, plot_stroke, pyplot, run_each, save_figure, write_results
from twin.metrics import STROKE_PREFIX, change_text, results
from twin.studies.optimal_bound import bound_section

SCENE = "foup_xy"


@dataclass
class Result:
    """The runs (``open_loop``, ``dobc``, ``lqg``, ``shaped_dobc``), the Kalman filter's FOUP acceleration
    estimate of the LQG run (``(n, axes)`` [m/s^2], row k predicting the state after step k - 1),
    ``results.json``'s content and the control VCA's stroke [m] (its end stops)."""

    runs: dict[str, Run]
    estimate: np.ndarray
    results: dict
    stroke_m: float


def estimate_accuracy(run: Run, estimate: np.ndarray) -> dict:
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


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, shaping: CancellationFilter,
          filter_path: str | Path, accel_seed: int = 0, bound: bool = True) -> Result:
    """Open loop, twin DOBC, LQG and shaped DOBC on ``dist``; with ``bound`` also the LP bound (~1 min).

    Parameters
    ----------
    model : mujoco.MjModel
        ``scene_foup_xy`` with friction on.
    dist : twin.disturbance.Disturbance
    out : Path
        Partial results go to ``out / "results.json"`` if a run is stopped.
    shaping : controllers.shaped_dobc.CancellationFilter
        The shaped DOBC's filter, fitting ``model`` (:func:`twin.design.filters.require_fit`).
    filter_path : str or Path
        Where ``shaping`` came from (recorded in the results).
    accel_seed : int
        Seed of the accelerometer noise the LQG reads.
    """
    cur, axes = dist.current_a, dist.axes
    lqg = twin_lqg(model, axes)
    lqg.record(len(cur))
    info = {"scene": SCENE, "disturbance": dist.source, "shaped_dobc_filter": str(filter_path)}
    runs = run_each({
        "open_loop": lambda: run(model, cur, None, axes=axes),
        "dobc": lambda: run(model, cur, twin_dobc(model, axes), axes=axes),
        "lqg": lambda: run(model, cur, lqg, axes=axes, accel_seed=accel_seed),
        "shaped_dobc": lambda: run(model, cur, twin_shaped_dobc(model, axes, shaping), axes=axes)}, out, info)
    kalman = estimate_accuracy(runs["lqg"], lqg.estimate_log)
    extra = {**info, "kalman_foup_estimate": kalman, "lqg": describe(lqg)}
    if bound:
        extra["bound"], _ = bound_section(model, cur, axes, runs)
    return Result(runs, lqg.estimate_log, results(runs, "shaped_dobc", extra=extra),
                  scene_actuator(model, axes[0])["stroke_m"])


def save(result: Result, out: Path) -> None:
    """``foup_xy_advanced.png`` and ``results.json`` into ``out``."""
    save_figure(figure(result.runs, result.estimate, result.stroke_m), out / "foup_xy_advanced.png")
    write_results(out / "results.json", result.results)


def print_summary(result: Result) -> None:
    """Every run's peaks, the Kalman filter's accuracy, the bound (if run) and the main controller's
    peak changes."""
    res = result.results
    runs = res["runs"]
    print(f"{'signal':<14}" + "".join(f"{k:>12}" for k in runs))
    for sig in runs["open_loop"]:
        if sig.startswith(STROKE_PREFIX):
            continue
        scale = 1e6 if sig.startswith("hand_unit") else 1.0
        print(f"{sig:<14}" + "".join(f"{scale * runs[k][sig]:>12.3f}" for k in runs))
    for a, k in res["kalman_foup_estimate"].items():
        print(f"Kalman FOUP estimate {a}: RMS error {100 * k['relative_rms_error']:.1f} % of the signal, "
              f"correlation {k['correlation']:.4f}")
    if "bound" in res:
        for a in names.AXES:
            e = res["bound"].get(f"foup_acc_{a}")
            if e:
                print(f"bound foup_acc_{a}: {e['peak']:.4f} m/s^2; " + ", ".join(
                    f"{k} {v['peak']:.3f}" for k, v in e["controllers"].items() if k != "open_loop"))
    m = res["metrics"]
    print(f"{res['main_controller']}: FOUP peak change " + " / ".join(
        change_text(m[f"foup_acc_{a}"]["reduction"], 1) for a in names.AXES if f"foup_acc_{a}" in m)
        + f", end-stop hits {m['end_stop_hits']}, saturated {100 * m['saturation_fraction']:.1f} % of samples")


def figure(runs: dict, estimate: np.ndarray, stroke_m: float):
    """Per axis: the FOUP acceleration open loop / DOBC / LQG / shaped DOBC, the Kalman estimate over the
    twin's, and the magnets' strokes against their end stops at +-``stroke_m`` [m]."""
    plt = pyplot()
    axes = runs["open_loop"].axes
    fig, grid = plt.subplots(len(axes), 3, figsize=(15, 3.0 * len(axes)), squeeze=False)
    lq = runs["lqg"]
    styles = {"open_loop": "k-", "dobc": "r-", "lqg": "b-", "shaped_dobc": "g-"}
    shown = {name: runs[name] for name in styles if name in runs}
    for i, a in enumerate(axes):
        for name, r in shown.items():
            grid[i, 0].plot(r.t, r.foup_acc[:, i], styles[name], lw=0.7, label=name.replace("_", " "))
        plot_stroke(grid[i, 2], shown, i, stroke_m, styles=tuple(styles[n] for n in shown))
        grid[i, 1].plot(lq.t[:-1], lq.foup_acc[:-1, i], "k-", lw=0.8, label="twin (LQG run)")
        grid[i, 1].plot(lq.t[:-1], estimate[1:len(lq.t), i], "c--", lw=0.8, label="Kalman estimate")
        grid[i, 0].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        grid[i, 1].set_ylabel(f"a_FOUP,{a} [m/s^2]")
    return finish_time_grid(fig, grid)
