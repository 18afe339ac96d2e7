"""Which bearing friction law reproduces the thesis' lag of the measurement behind its fitted model (future work 6).

The thesis (Figures 3-3, 3-5) finds the measured FRF lagging its fitted linear model by about 15 deg (testbed +
hand unit, eq 3.8) and 8 deg (single-axis FOUP, eq 3.12), blames the linear bearing of the actuation-VCA coil
and leaves the mechanism open. The laws of :mod:`twin.friction` are compared on the twin: none (the lag must
vanish: a check of the measurement itself), Coulomb as MuJoCo's ``frictionloss`` ships it, and Coulomb,
Stribeck and LuGre with their force level calibrated per scene to the thesis' lag; then each law at the first
scene's level on the other scenes (one bearing for both).

The lag is measured as on the testbed (``sysid.sweep`` lock-in, current adapted to the thesis' sweep amplitude
of hand-unit motion) at a handful of frequencies, against the friction-free linear model (the twin's
``mjd_transitionFD`` linearization). A describing function (:func:`twin.friction.describing_function`)
predicts it and sets the calibration's first guess.
"""
from __future__ import annotations

import math
import multiprocessing as mp
import os
import queue
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from controllers.constants import FRICTION_LAG_DEG, SWEEP_AMPLITUDE_M
from sysid.features import extrema
from sysid.lockin import lockin
from sysid.progress import progress_bar
from sysid.sweep import check_grid
from twin import friction
from twin.errors import InputError
from twin.identify import FEATURE_DF_HZ, axis_names, default_grid
from twin.io import partial_on_stop, pyplot, save_figure, write_results
from twin.linearize import linearize
from twin.scenes import SCENES, home_qpos, load_model, scene_name

#: the scenes of the study: the thesis' one-axis configurations whose lag it reports
STUDY_SCENES = ("hand_unit_x", "foup_x")
#: the thesis' extra lag of the measurement behind its fitted model per scene [deg] (Figures 3-3, 3-5)
THESIS_LAG_DEG = {s: FRICTION_LAG_DEG[SCENES[s][2]] for s in STUDY_SCENES}
#: the study's laws: name -> shape whose force level is calibrated
SHAPES = {"coulomb": friction.coulomb(1.0), "stribeck": friction.CANUDAS_STRIBECK, "lugre": friction.CANUDAS_LUGRE}
#: colour and legend of each law in the figure
LAW_STYLE = {"none": ("k", "none"), "coulomb_mujoco": ("tab:gray", "Coulomb, MuJoCo frictionloss (shipped)"),
             "coulomb": ("tab:blue", "Coulomb"), "stribeck": ("tab:orange", "Stribeck"),
             "lugre": ("tab:green", "LuGre")}


@dataclass
class Result:
    """The study's numbers, JSON-ready: ``results.json`` without its ``partial`` flag."""

    results: dict


def band(scene, points: int = 6, fmin_hz: float = 0.5) -> np.ndarray:
    """``points`` log-spaced frequencies from ``fmin_hz`` to the top of the thesis' grid (25 Hz without the
    FOUP, 15 Hz with it) [Hz]."""
    top = default_grid(load_model(scene))[1]
    if points < 2 or not (0 < fmin_hz < top):
        raise InputError(f"band: points = {points} must be >= 2 and fmin = {fmin_hz:g} Hz in (0, {top:g}) Hz on "
                         f"{scene_name(scene)} (the top of its thesis sweep grid)")
    return np.geomspace(fmin_hz, top, points)


@dataclass
class Linear:
    """The friction-free linear model of a scene: drive-point response ``H`` [m/N] and force constant [N/A]."""

    scene: str
    h_m_per_n: np.ndarray
    gear_n_per_a: float
    f_hz: np.ndarray


def linear_model(scene, f_hz, axis: str = "x") -> Linear:
    """:class:`Linear` of ``scene`` at ``f_hz`` [Hz] (``mjd_transitionFD`` at the rest state, friction off)."""
    model = load_model(scene)
    act, sen = axis_names(model, axis)
    gear = float(model.actuator(act).gear[0])
    h = linearize(model, home_qpos(model)).frequency_response(act, sen, f_hz) / gear
    return Linear(scene_name(scene), h, gear, np.asarray(f_hz, dtype=float))


def _dwell(plant: friction.BearingPlant, current_a: float, f_hz: float, theta: float, periods: int, settle_tol: float,
           max_settle_s: float) -> tuple[complex, float, float]:
    """Sine dwell at a fixed current: settle (one-period lock-ins agreeing to ``settle_tol``, at least two
    periods, at most ``max_settle_s``), then lock in ``periods`` periods. Returns (phasor of the output,
    phase at the end [rad], simulated time [s])."""
    w = 2 * np.pi * f_hz * plant.dt
    n_period = max(1, int(round(1.0 / (f_hz * plant.dt))))

    def run(n):
        nonlocal theta
        th = theta + w * np.arange(n)
        theta = float((theta + w * n) % (2 * np.pi))
        return lockin(plant.advance((current_a * np.sin(th))[None, :, None])[0, :, 0], th)

    last, settled = None, 0
    while True:
        y = run(n_period)
        settled += n_period
        if (settled >= 2 * n_period and abs(y - last) <= settle_tol * abs(y)) or settled * plant.dt >= max_settle_s:
            break
        last = y
    return run(periods * n_period), theta, (settled + periods * n_period) * plant.dt


def measure_lag(scene, law, f_hz, *, lin: Linear | None = None, amplitude_m: float = SWEEP_AMPLITUDE_M,
                periods: int = 4, settle_tol: float = 3e-3, max_settle_s: float = 3.0, amplitude_tol: float = 0.02,
                max_dwells: int = 8, on_frequency=None) -> dict:
    """Lock-in sweep of the twin with ``law`` at each frequency, lag behind the friction-free linear model.

    As section 3.2.1 (``sysid.lockin``, the current adapted to the output amplitude, eqs 3.5-3.7), but the
    adaptation is repeated at each frequency until the bearing moves by ``amplitude_m`` within
    ``amplitude_tol``: friction makes the gain depend on the amplitude, and the one-step rule
    ``I = X / |H|`` then overshoots back and forth near a resonance (601, 122, 273, 169, 220, 189, 206 um on
    ``hand_unit_x`` at 11.4 Hz) or runs away where the bristles hold. Each frequency starts from rest at
    the linear model's current; the next current is a log-log secant on the measured amplitudes; the sine
    runs on continuously, each dwell settling before its window.

    Returns
    -------
    dict
        ``f_hz``, ``lag_deg`` (positive: the twin lags), ``median_lag_deg``, ``output_amplitude_m``,
        ``amplitude_converged`` (per frequency), ``simulated_s``.
    """
    f = np.asarray(f_hz, dtype=float)
    lin = lin if lin is not None else linear_model(scene, f)
    plant = friction.BearingPlant(scene, law)
    check_grid(f, plant.dt)
    i_max = float(np.min(np.abs(plant.input_limits)))
    lags, amps, converged, sim = [], [], [], 0.0
    for fi, hi in zip(f, lin.h_m_per_n):
        plant.reset(1)
        current, theta, tried = min(amplitude_m / (abs(hi) * lin.gear_n_per_a), i_max), 0.0, []
        for _ in range(max_dwells):
            y, theta, t = _dwell(plant, current, float(fi), theta, periods, settle_tol, max_settle_s)
            sim += t
            tried.append((current, abs(y)))
            if abs(abs(y) / amplitude_m - 1) <= amplitude_tol:
                break
            slope = 1.0  # d ln(amplitude) / d ln(current): 1 for a linear plant
            if len(tried) > 1 and tried[-1][0] != tried[-2][0] and tried[-1][1] > 0 and tried[-2][1] > 0:
                slope = float(np.clip(np.log(tried[-1][1] / tried[-2][1]) / np.log(tried[-1][0] / tried[-2][0]),
                                      0.3, 5.0))
            current = float(min(current * (amplitude_m / max(abs(y), 1e-12)) ** (1.0 / slope), i_max))
        h_meas = y / current / lin.gear_n_per_a
        lags.append(float(np.degrees(np.angle(hi / h_meas))))
        amps.append(float(abs(y)))
        converged.append(bool(abs(abs(y) / amplitude_m - 1) <= amplitude_tol))
        if on_frequency is not None:
            on_frequency()
    return {"f_hz": f.tolist(), "lag_deg": lags, "median_lag_deg": float(np.median(lags)),
            "output_amplitude_m": amps, "amplitude_converged": converged, "simulated_s": sim}


def df_median_lag(law, lin: Linear, amplitude_m: float = SWEEP_AMPLITUDE_M) -> float:
    """Median over ``lin.f_hz`` of the lag the describing function of ``law`` predicts [deg]."""
    n = friction.describing_function(law, amplitude_m, lin.f_hz)
    return float(np.median(friction.df_lag_deg(n, lin.h_m_per_n)))


def df_level(shape, lin: Linear, target_deg: float, amplitude_m: float = SWEEP_AMPLITUDE_M) -> float:
    """Force-level factor of ``shape`` whose describing function puts the median lag at ``target_deg``."""
    def err(log_level):
        return df_median_lag(shape.scaled(math.exp(log_level)), lin, amplitude_m) - target_deg

    # the median is not monotonic in the level (LuGre: stiff enough, the bristles hold and the lag falls
    # again): the first crossing on a log grid is the weakest friction that lags by the target
    grid = np.log(np.geomspace(1e-3, 1e2, 21))
    errs = [err(g) for g in grid]
    for a, b, ea, eb in zip(grid[:-1], grid[1:], errs[:-1], errs[1:]):
        if ea <= 0 <= eb:
            return float(math.exp(brentq(err, a, b, xtol=1e-4)))
    raise InputError(f"no force level of {shape} lags the median by {target_deg} deg (describing function, "
                     f"levels 1e-3..1e2: {min(errs) + target_deg:.1f}..{max(errs) + target_deg:.1f} deg)")


def calibrate(scene, shape, target_deg: float, f_hz, *, lin: Linear, tol_deg: float = 0.5, max_runs: int = 3,
              on_frequency=None, **kw) -> dict:
    """Force level of ``shape`` (``shape.scaled(level)``) whose measured median lag is ``target_deg``.

    First guess from the describing function (:func:`df_level`); then sweeps, the level corrected by
    ``tan(target) / tan(measured)`` after the first and by a secant after that, until the median is within
    ``tol_deg`` or ``max_runs`` sweeps are done. Returns the closest run: ``level``, ``law``, ``measured``
    (:func:`measure_lag`) and the ``history`` of (level, median lag).
    """
    level = df_level(shape, lin, target_deg)
    runs = []
    for i in range(max_runs):
        r = measure_lag(scene, shape.scaled(level), f_hz, lin=lin, on_frequency=on_frequency, **kw)
        runs.append((level, r))
        err = r["median_lag_deg"] - target_deg
        if abs(err) <= tol_deg or i == max_runs - 1:
            break
        if len(runs) == 1 or runs[-1][1]["median_lag_deg"] == runs[-2][1]["median_lag_deg"]:
            measured = max(r["median_lag_deg"], 0.1)
            level *= math.tan(math.radians(target_deg)) / math.tan(math.radians(measured))
        else:
            (l0, r0), (l1, r1) = runs[-2], runs[-1]
            slope = (r1["median_lag_deg"] - r0["median_lag_deg"]) / (l1 - l0)
            level = max(l1 - err / slope, 0.1 * l1) if slope > 0 else l1 * 1.2 if err < 0 else l1 / 1.2
    level, best = min(runs, key=lambda lr: abs(lr[1]["median_lag_deg"] - target_deg))
    return {"level": level, "law": shape.scaled(level), "measured": best,
            "history": [{"level": lv, "median_lag_deg": rr["median_lag_deg"]} for lv, rr in runs]}


def _summary(lin: Linear, law, measured: dict) -> dict:
    f = np.asarray(measured["f_hz"])
    lag = np.asarray(measured["lag_deg"])
    df = friction.df_lag_deg(friction.describing_function(law, SWEEP_AMPLITUDE_M, f), lin.h_m_per_n)
    below = f < top_resonance_hz(lin.scene)
    return {"parameters": friction.law_parameters(law), **measured,
            "range_below_top_resonance_deg": [float(lag[below].min()), float(lag[below].max())],
            "df_lag_deg": df.tolist(), "df_median_lag_deg": float(np.median(df))}


def top_resonance_hz(scene) -> float:
    """Highest resonance of the friction-free linear model within the thesis' grid [Hz]."""
    fmin, top, _ = default_grid(load_model(scene))
    fine = np.arange(fmin, top, FEATURE_DF_HZ)
    lin = linear_model(scene, fine)
    return float(max(extrema(fine, lin.h_m_per_n)["resonances_hz"]))


def _case(task: tuple) -> tuple:
    """One study case (run in a worker): ``(kind, scene, law_name, points, fmin_hz, periods, tol_deg, level)``."""
    kind, s, law_name, points, fmin_hz, periods, tol_deg, level = task[:8]
    tick = task[8] if len(task) > 8 else None
    f = band(s, points, fmin_hz)
    lin = linear_model(s, f)

    def on_frequency():
        if tick is not None:
            tick.put(1)

    if kind == "fixed":
        law = None if law_name == "none" else friction.FrictionLoss(friction.shipped_friction_n(s))
        out = _summary(lin, law, measure_lag(s, law, f, lin=lin, periods=periods, on_frequency=on_frequency))
    elif kind == "calibrate":
        cal = calibrate(s, SHAPES[law_name], THESIS_LAG_DEG[scene_name(s)], f, lin=lin, tol_deg=tol_deg,
                        periods=periods, on_frequency=on_frequency)
        out = {**_summary(lin, cal["law"], cal["measured"]), "level": cal["level"], "calibration": cal["history"]}
    else:  # "level": a given force level
        law = SHAPES[law_name].scaled(level)
        out = {**_summary(lin, law, measure_lag(s, law, f, lin=lin, periods=periods, on_frequency=on_frequency)),
               "level": level}
    return kind, scene_name(s), law_name, out


def _run_cases(tasks: list[tuple], workers: int, bar, done) -> None:
    """Run ``tasks`` through :func:`_case` on ``workers`` processes (1: here), ``done(result)`` for each."""
    if workers <= 1:
        for t in tasks:
            done(_case(t + (None,)))
        return
    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager, ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        ticks = manager.Queue()
        pending = {pool.submit(_case, t + (ticks,)) for t in tasks}
        try:
            while pending:
                finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                while True:
                    try:
                        bar.update(ticks.get_nowait())
                    except queue.Empty:
                        break
                bar.total = max(bar.total, bar.n)
                for fut in finished:
                    done(fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def study(scenes=STUDY_SCENES, *, out: Path | None = None, points: int = 6, fmin_hz: float = 0.5, periods: int = 4,
          tol_deg: float = 0.5, workers: int | None = None, progress: bool = True) -> Result:
    """Lag of every law on every scene; each law's force level calibrated per scene to the thesis' lag.

    Laws: ``none``; ``coulomb_mujoco`` (the scene's shipped ``frictionloss`` as MuJoCo applies it);
    ``coulomb``, ``stribeck`` and ``lugre`` (:data:`SHAPES`, force level calibrated by :func:`calibrate`).
    Then the one-bearing check: each law at the first scene's calibrated level, run on the other scenes.

    Parameters
    ----------
    scenes : sequence of str
        Scenes with a thesis lag (:data:`THESIS_LAG_DEG`).
    out : Path, optional
        Folder whose ``results.json`` gets the cases finished so far, marked partial, after each case and
        if the study is stopped.
    points, fmin_hz : int, float
        Sweep frequencies per case, log-spaced from ``fmin_hz`` [Hz] (:func:`band`).
    periods : int
        Lock-in periods per frequency (>= 1).
    tol_deg : float
        Calibration tolerance on the median lag [deg] (> 0).
    workers : int, optional
        Processes (default: 2 or the cores there are); each case is deterministic, so the result does not
        depend on it.
    """
    if periods < 1:
        raise InputError(f"lock-in periods = {periods} must be >= 1")
    if workers is not None and workers < 1:
        raise InputError(f"worker count {workers} must be >= 1")
    if not tol_deg > 0:
        raise InputError(f"calibration tolerance {tol_deg} deg must be > 0")
    for s in scenes:
        if scene_name(s) not in THESIS_LAG_DEG:
            raise InputError(f"scene {scene_name(s)!r} has no thesis lag to calibrate to; use "
                             f"{', '.join(THESIS_LAG_DEG)}")
    done: dict = {}

    def keep(res):
        done.clear()
        done.update(res)
        if out is not None:
            write_results(out / "results.json", {**res, "partial": True})

    stop = nullcontext() if out is None else partial_on_stop(out / "results.json", "friction_models",
                                                             kept=lambda: dict(done))
    with stop:
        res = _study(scenes, points, fmin_hz, periods, tol_deg, workers, progress, keep)
    return Result(res)


def _study(scenes, points: int, fmin_hz: float, periods: int, tol_deg: float, workers: int | None, progress: bool,
           on_case) -> dict:
    """:func:`study`'s cases; ``on_case(results)`` after each."""
    names = [scene_name(s) for s in scenes]
    workers = workers or min(2, os.cpu_count() or 1)
    res = {"amplitude_m": SWEEP_AMPLITUDE_M, "periods": periods, "tol_deg": tol_deg,
           "scenes": {n: {"thesis_lag_deg": THESIS_LAG_DEG[n], "f_hz": band(s, points, fmin_hz).tolist(),
                          "top_resonance_hz": top_resonance_hz(s)} for s, n in zip(scenes, names)},
           "laws": {}, "one_bearing": {}}
    tasks = [("fixed", s, law, points, fmin_hz, periods, tol_deg, None) for s in scenes
             for law in ("none", "coulomb_mujoco")]
    tasks += [("calibrate", s, law, points, fmin_hz, periods, tol_deg, None) for s in scenes for law in SHAPES]
    # a calibration takes 1-3 sweeps: counted as 2 until it is done
    bar = progress_bar(total=points * (len(tasks) + len(SHAPES) * (len(scenes) + len(scenes) - 1)), unit="freq",
               desc="friction study", enabled=progress)

    def done(result):
        kind, name, law_name, case = result
        res["one_bearing" if kind == "level" else "laws"].setdefault(law_name, {})[name] = case
        if progress and workers <= 1:
            bar.update(points)
        bar.set_postfix_str(f"{name} {law_name} done")
        if on_case:
            on_case(res)

    try:
        _run_cases(tasks, workers, bar, done)
        first = names[0]
        _run_cases([("level", s, law, points, fmin_hz, periods, tol_deg, res["laws"][law][first]["level"])
                    for s in scenes[1:] for law in SHAPES], workers, bar, done)
    finally:
        bar.total = bar.n
        bar.close()
    order = ["none", "coulomb_mujoco", *SHAPES]  # the same key order whichever case finished first
    res["laws"] = {k: {n: res["laws"][k][n] for n in names} for k in order}
    res["one_bearing"] = {k: {n: {**res["one_bearing"][k][n], "level_from": first} for n in names[1:]}
                          for k in SHAPES}
    res["reproduces_both"] = [k for k, v in res["laws"].items()
                              if all(abs(v[n]["median_lag_deg"] - THESIS_LAG_DEG[n]) <= tol_deg for n in names)]
    res["one_bearing_reproduces_both"] = [
        k for k, v in res["one_bearing"].items()
        if all(abs(res["laws"][k][first]["median_lag_deg"] - THESIS_LAG_DEG[first]) <= tol_deg
               and abs(v[n]["median_lag_deg"] - THESIS_LAG_DEG[n]) <= tol_deg for n in names[1:])]
    return res


def save(result: Result, out: Path) -> None:
    """``results.json`` and ``friction_models.png`` into ``out``."""
    write_results(out / "results.json", {**result.results, "partial": False})
    save_figure(figure(result.results), out / "friction_models.png")


def print_summary(result: Result) -> None:
    """The table of median lags and which laws reproduce the thesis' lag on every scene."""
    res = result.results
    print(table(res))
    print(f"reproduce both medians within {res['tol_deg']} deg, level per scene: {res['reproduces_both'] or 'none'}; "
          f"one bearing for both scenes: {res['one_bearing_reproduces_both'] or 'none'}")


def figure(res: dict):
    """Lag behind the linear model vs frequency per law and scene, and each calibrated law's force loop."""
    plt = pyplot()
    scenes = list(res["scenes"])
    fig, axes = plt.subplots(1, len(scenes) + 1, figsize=(5.2 * (len(scenes) + 1), 4.4))
    for ax, s in zip(axes, scenes):
        for law, per_scene in res["laws"].items():
            if s not in per_scene:
                continue
            color, label = LAW_STYLE[law]
            r = per_scene[s]
            ax.semilogx(r["f_hz"], r["lag_deg"], "o-", color=color, ms=4, label=f"{label} ({r['median_lag_deg']:.1f})")
            ax.semilogx(r["f_hz"], r["df_lag_deg"], ":", color=color, lw=0.9)
        for law, per_scene in res.get("one_bearing", {}).items():
            if s in per_scene:
                r = per_scene[s]
                ax.semilogx(r["f_hz"], r["lag_deg"], "x--", color=LAW_STYLE[law][0], ms=5, lw=0.8,
                            label=f"{LAW_STYLE[law][1]}, {r['level_from']} level ({r['median_lag_deg']:.1f})")
        target = res["scenes"][s]["thesis_lag_deg"]
        ax.axhline(target, color="r", ls="--", lw=1.0, label=f"thesis {target:g} deg")
        ax.axvline(res["scenes"][s]["top_resonance_hz"], color="0.6", lw=0.6)
        ax.axhline(0, color="0.3", lw=0.5)
        ax.set_title(f"{s}: lag of the twin behind its friction-free linear model\n(median in legend; dotted: "
                     f"describing function)", fontsize=8.5)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("lag [deg]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5, loc="lower left")
    ax = axes[-1]
    first = scenes[0]
    vv = np.linspace(-0.01, 0.01, 801)
    for law in SHAPES:
        if first not in res["laws"].get(law, {}):
            continue
        obj = friction.law_from_parameters(res["laws"][law][first]["parameters"])
        color = LAW_STYLE[law][0]
        _, v, force = friction.force_trace(obj, SWEEP_AMPLITUDE_M, 5.0)
        ax.plot(v * 1e3, force, "-", color=color, lw=1.2,
                label=f"{LAW_STYLE[law][1]}: {SWEEP_AMPLITUDE_M * 1e6:g} um at 5 Hz")
        _, v, force = friction.force_trace(obj, SWEEP_AMPLITUDE_M, 0.5)
        ax.plot(v * 1e3, force, "--", color=color, lw=0.9, label="  and at 0.5 Hz")
        steady = obj.steady_force(vv)
        ax.plot(vv * 1e3, steady, ":", color=color, lw=1.0)
    ax.set_xlabel("bearing velocity [mm/s]")
    ax.set_ylabel("friction force [N]")
    ax.set_title(f"force-velocity, levels calibrated on {first} (dotted: steady state)", fontsize=8.5)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def table(res: dict) -> str:
    """Plain-text table: median lag per law and scene, the level and the sub-resonant range."""
    scenes = list(res["scenes"])
    lines = [f"{'law':<16}" + "".join(f"{s + ' median [deg]':>26}{'range <f_top':>16}" for s in scenes)
             + "  parameters (first scene)"]
    lines.append(f"{'thesis':<16}" + "".join(f"{res['scenes'][s]['thesis_lag_deg']:>26.1f}{'':>16}" for s in scenes))
    rows = list(res["laws"].items()) + [(f"{k} (1 bearing)", v) for k, v in res.get("one_bearing", {}).items()]
    for law, per in rows:
        row = f"{law:<16}"
        for s in scenes:
            if s in per:
                lo, hi = per[s]["range_below_top_resonance_deg"]
                row += f"{per[s]['median_lag_deg']:>26.1f}{f'{lo:.1f}..{hi:.1f}':>16}"
            else:
                row += f"{'-':>26}{'':>16}"
        p = next(iter(per.values()))["parameters"]
        row += "  " + ", ".join(f"{k}={v:.4g}" for k, v in p.items() if k != "law" and v is not None)
        lines.append(row)
    return "\n".join(lines)
