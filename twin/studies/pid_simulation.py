"""The double PI against the open loop on the testbed-hand unit (Figures 4-3 and 4-4).

Figure 4-3's test inputs on the actuation VCA (a step and steady sines at 3, 8 and 20 Hz) show where the
inertial actuator has authority; the OHT disturbance profile (Figure 4-4) gives the contract's peaks and
reduction beside the thesis' 870 -> 315 um.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.constants import FIGURE_4_3_SINES_HZ, TESTBED_RESULTS
from controllers.dobc import THESIS_GAINS, DoublePI, PIGains
from twin.actuator import scene_actuator
from twin.closed_loop import Run, run
from twin.disturbance import Disturbance
from twin.io import plot_stroke, pyplot, save_figure, time_label, write_results
from twin.metrics import change_text, results
from twin.recording import write_recording

SCENE = "hand_unit_x"
NAME = "pid_simulation"
#: the thesis' open-loop and double-PI peaks and reduction of Figure 4-4
THESIS = {"open_loop_peak_um": TESTBED_RESULTS["open_loop_peak_um"], "pid_peak_um": TESTBED_RESULTS["pid_peak_um"],
          "reduction": TESTBED_RESULTS["pid_reduction"]}
#: Figure 4-3's inputs: amplitude of the step and the sines [A], the sines' frequencies [Hz], how long each
#: case runs [s], when the step comes [s] and how long the sines ramp in [s]
CASE_AMPLITUDE_A = 0.5
CASE_FREQUENCIES_HZ = FIGURE_4_3_SINES_HZ
CASE_DURATION_S = 2.0
STEP_TIME_S = 0.1
SINE_RAMP_S = 0.2


@dataclass
class Result:
    """The Figure 4-3 cases (name -> open-loop and double-PI runs) and their peaks, the profile's runs
    (``open_loop``, ``pid``) and ``results.json``'s content."""

    model: mujoco.MjModel
    cases: dict[str, tuple[Run, Run]]
    table: dict[str, dict]
    runs: dict[str, Run]
    results: dict


def controllers_for_gains(model: mujoco.MjModel, gains: PIGains) -> dict:
    """The controller whose PI gains a user may replace (checked stable before any run)."""
    return {"pid": DoublePI(float(model.opt.timestep), 1, gains)}


def cases(model: mujoco.MjModel, seconds: float) -> dict[str, np.ndarray]:
    """Figure 4-3's inputs on the actuation VCA: a step and ramped-in sines [A], ``(n, 1)`` each.

    Parameters
    ----------
    model : mujoco.MjModel
        Its step sets the sample period.
    seconds : float
        Length of each case [s].
    """
    dt = float(model.opt.timestep)
    t = np.arange(int(round(seconds / dt))) * dt
    out = {"step": np.where(t >= STEP_TIME_S, CASE_AMPLITUDE_A, 0.0)[:, None]}
    for f in CASE_FREQUENCIES_HZ:
        out[f"sine_{f:g}hz"] = (CASE_AMPLITUDE_A * np.sin(2 * np.pi * f * t) * np.clip(t / SINE_RAMP_S, 0, 1))[:, None]
    return out


def study(model: mujoco.MjModel, dist: Disturbance, *, gains: PIGains | None = None) -> Result:
    """Open loop and the double PI (the thesis' gains, or ``gains``) on Figure 4-3's cases and on ``dist``.

    A case's peak [m] is over the whole step response, and over the second half of a sine (once it is
    steady).
    """
    dt = float(model.opt.timestep)
    gains = THESIS_GAINS if gains is None else gains
    rows, table = {}, {}
    for name, d in cases(model, CASE_DURATION_S).items():
        ol, pi = run(model, d, None), run(model, d, DoublePI(dt, 1, gains))
        rows[name] = (ol, pi)
        sel = slice(None) if name == "step" else slice(len(d) // 2, None)
        table[name] = {"open_loop_peak_m": float(np.max(np.abs(ol.hand_unit[sel]))),
                       "pid_peak_m": float(np.max(np.abs(pi.hand_unit[sel])))}
    runs = {"open_loop": run(model, dist.current_a, None, pose_every=100),
            "pid": run(model, dist.current_a, DoublePI(dt, 1, gains), pose_every=100)}
    res = results(runs, "pid", extra={"scene": SCENE, "disturbance": dist.source,
                                      "record_start_s": dist.record_start_s, "cases": table, "thesis": THESIS})
    return Result(model, rows, table, runs, res)


def save(s: Result, out: Path, full_rate: bool = False) -> None:
    """``recording.rrd`` (``full_rate``: every sample), ``pid_simulation.png`` and ``results.json`` into ``out``."""
    write_recording(out / "recording.rrd", s.runs, title=NAME, model=s.model, poses=s.runs["pid"].extra["poses"],
                    full_rate=full_rate,
                    cases={c: {"open_loop": ol, "pid": pi} for c, (ol, pi) in s.cases.items()})
    save_figure(figure({**s.cases, "profile": (s.runs["open_loop"], s.runs["pid"])},
                       scene_actuator(s.model, "x")["stroke_m"], s.results.get("record_start_s", 0.0),
                       title=f"{NAME} on {SCENE}: the twin's double PI; profile {s.results['disturbance']}"),
                out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Peaks per case and on the profile [um], beside the thesis'."""
    print(f"{'case':<12} {'open loop [um]':>15} {'double PI [um]':>15}")
    for name, r in s.table.items():
        print(f"{name:<12} {r['open_loop_peak_m'] * 1e6:>15.1f} {r['pid_peak_m'] * 1e6:>15.1f}")
    m = s.results["metrics"]["hand_unit_x"]
    print(f"{'profile':<12} {m['open_loop_peak'] * 1e6:>15.1f} {m['closed_loop_peak'] * 1e6:>15.1f}   change "
          f"{change_text(m['reduction'])} (thesis: {THESIS['open_loop_peak_um']:g} -> {THESIS['pid_peak_um']:g} um, "
          f"{change_text(THESIS['reduction'])}); end-stop hits {s.results['metrics']['end_stop_hits']}")


def figure(rows: dict, stroke_m: float, record_start_s: float = 0.0, title: str | None = None):
    """Per case (name -> (open, PI) runs): the hand-unit displacement, open loop and double PI, and beside it
    the magnets' strokes against their end stops at +-``stroke_m`` [m]; the last row's time axis (the profile's)
    says where its reference starts (``record_start_s`` [s]); ``title``: the scenario and its disturbance."""
    plt = pyplot()
    fig, grid = plt.subplots(len(rows), 2, figsize=(13, 2.2 * len(rows)), sharex=False, squeeze=False,
                             width_ratios=[3, 2])
    for (ax, ax_s), (name, (ol, pi)) in zip(grid, rows.items()):
        ax.plot(ol.t, ol.hand_unit[:, 0] * 1e6, "k-", lw=0.9, label="open loop")
        ax.plot(pi.t, pi.hand_unit[:, 0] * 1e6, "r-", lw=0.9, label="double PI")
        ax.set_ylabel("x_HU [um]")
        ax.set_title(name.replace("_", " "), fontsize=9)
        plot_stroke(ax_s, {"open loop": ol, "double PI": pi}, 0, stroke_m)
        ax_s.set_ylabel("stroke [mm]")
        for a in (ax, ax_s):
            a.grid(True, alpha=0.3)
    grid[0, 0].legend(fontsize=8, loc="upper right")
    for a in grid[-1]:
        a.set_xlabel(time_label(record_start_s))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
