"""The double PI against the DOBC on the testbed-hand unit (Figures 4-4 and 4-7, Table 4.2, the 30 % threshold).

The main controllers are tuned on the twin (:mod:`twin.design.tuning`): ``pid`` and ``dobc``. Beside them
run the thesis' recipes as printed, ``pid_thesis`` (section 4.2.1's gains) and ``dobc_thesis`` (eq 4.1's
observer on this scene's lumped X1/F, Tustin), on the same disturbance. Table 4.2 pairs each open-loop
displacement peak with the controlled one (:func:`twin.metrics.peak_ratios`); the thesis' DOBC keeps the
hand unit within 30 % of the largest open-loop peak.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.constants import OBSERVER_Q_HAND_UNIT_RAD_S, TESTBED_RESULTS, THRESHOLD_SHARE
from controllers.dobc import DoublePI, PIGains
from twin.closed_loop import Run, run
from twin.design.tuning import TWIN_TUNING, thesis_dobc, twin_dobc, twin_pid
from twin.disturbance import Disturbance
from twin.io import pyplot, run_each, save_figure, write_json
from twin.metrics import peak_ratios, results
from twin.recording import write_recording

SCENE = "hand_unit_x"
NAME = "testbed_pid_vs_dobc"
#: the controllers the recording and the figure show
SHOWN = ("open_loop", "pid", "dobc")


@dataclass
class Result:
    """The runs (``open_loop``, ``pid``, ``dobc``, ``pid_thesis``, ``dobc_thesis``), the threshold [m] and
    ``results.json``'s content."""

    model: mujoco.MjModel
    runs: dict[str, Run]
    threshold_m: float
    results: dict


def controllers(model: mujoco.MjModel, gains: PIGains | None = None) -> dict:
    """Twin-tuned double PI and DOBC (``pid``, ``dobc``; their PI gains replaced by ``gains`` if given), and
    the thesis' recipes as printed (``pid_thesis``: section 4.2.1's gains; ``dobc_thesis``: eq 4.1's recipe
    on this scene's lumped X1/F, Tustin at the scene's step)."""
    return {"pid": twin_pid(model, "x", gains=gains), "dobc": twin_dobc(model, "x", "tustin", gains=gains),
            "pid_thesis": DoublePI(float(model.opt.timestep)),
            "dobc_thesis": thesis_dobc(model, "x", OBSERVER_Q_HAND_UNIT_RAD_S, "tustin")}


def controllers_for_gains(model: mujoco.MjModel, gains: PIGains) -> dict:
    """The controllers whose PI gains a user may replace (each checked stable before any run)."""
    return {k: v for k, v in controllers(model, gains).items() if k in ("pid", "dobc")}


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, gains: PIGains | None = None) -> Result:
    """Open loop and the four controllers on ``dist``; ``gains`` replaces the twin-tuned PI gains. Partial
    results go to ``out / "results.json"`` if a run is stopped."""
    info = {"scene": SCENE, "disturbance": dist.source}
    runs = run_each(
        {"open_loop": lambda: run(model, dist.current_a, None, pose_every=100),
         **{name: (lambda c=c, name=name: run(model, dist.current_a, c, pose_every=100 if name == "dobc" else None))
            for name, c in controllers(model, gains).items()}}, out, info)
    ol = runs["open_loop"].hand_unit[:, 0]
    threshold = THRESHOLD_SHARE * float(np.max(np.abs(ol)))
    table = peak_ratios(runs["open_loop"].t, ol, {k: runs[k].hand_unit[:, 0] for k in ("pid", "dobc")})
    within = {k: bool(np.max(np.abs(runs[k].hand_unit[:, 0])) <= threshold) for k in ("pid", "dobc")}
    other = {k: results(runs, k)["metrics"] for k in ("pid", "pid_thesis", "dobc_thesis")}
    res = results(runs, "dobc", extra={**info, "table_4_2": table, "threshold_30_percent_m": threshold,
                                       "within_threshold": within, "pid_metrics": other["pid"],
                                       "thesis_recipe_metrics": other, "tuning": asdict(TWIN_TUNING),
                                       "thesis": dict(TESTBED_RESULTS),
                                       "gains_si": None if gains is None else asdict(gains)})
    return Result(model, runs, threshold, res)


def save(s: Result, out: Path) -> None:
    """``recording.rrd``, ``testbed_pid_vs_dobc.png`` and ``results.json`` into ``out``."""
    write_recording(out / "recording.rrd", {k: s.runs[k] for k in SHOWN}, title=NAME, model=s.model,
                    poses=s.runs["dobc"].extra["poses"])
    save_figure(figure(s.runs, s.threshold_m), out / f"{NAME}.png")
    write_json(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Table 4.2, each controller's largest peak, end-stop hits and threshold verdict, and the thesis'."""
    res = s.results
    share = f"{100 * THRESHOLD_SHARE:.0f} %"
    print(f"{'peak':>4} {'t [s]':>6} {'open [um]':>10} {'PID [um]':>9} {'DOBC [um]':>10} {'PID ratio':>10} "
          f"{'DOBC ratio':>11}")
    for k, r in enumerate(res["table_4_2"], 1):
        print(f"{k:>4} {r['t_s']:>6.2f} {r['open_loop_m'] * 1e6:>10.1f} {r['pid_m'] * 1e6:>9.1f} "
              f"{r['dobc_m'] * 1e6:>10.1f} {r['pid_ratio']:>10.3f} {r['dobc_ratio']:>11.3f}")
    for name in ("pid", "dobc", "pid_thesis", "dobc_thesis"):
        m = res["metrics"] if name == "dobc" else res["thesis_recipe_metrics"][name]
        hit = res["within_threshold"].get(name)
        print(f"{name}: largest peak {m['hand_unit_x']['open_loop_peak'] * 1e6:.0f} -> "
              f"{m['hand_unit_x']['closed_loop_peak'] * 1e6:.0f} um ({100 * m['hand_unit_x']['reduction']:+.0f} %), "
              f"end-stop hits {m['end_stop_hits']}" + ("" if hit is None else f", within {share}: {hit}"))
    t = TESTBED_RESULTS
    print(f"thesis: PID {t['open_loop_peak_um']:g} -> {t['pid_peak_um']:g} um ({100 * t['pid_reduction']:.0f} %), "
          f"DOBC {t['open_loop_peak_um']:g} -> {t['dobc_peak_um']:g} um ({100 * t['dobc_reduction']:.0f} %), "
          f"DOBC always within {share}")


def figure(runs: dict, threshold_m: float):
    """Hand-unit displacement of the open loop, double PI and DOBC, and the threshold band [um]."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 4))
    for (name, r), style in zip(((k, runs[k]) for k in SHOWN), ("k-", "r-", "y-")):
        ax.plot(r.t, r.hand_unit[:, 0] * 1e6, style, lw=0.9, label=name.replace("_", " "))
    ax.axhspan(-threshold_m * 1e6, threshold_m * 1e6, color="b", alpha=0.12,
               label=f"{100 * THRESHOLD_SHARE:.0f} % of the open-loop peak")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("x_HU [um]")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
