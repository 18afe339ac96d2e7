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
from twin.actuator import scene_actuator
from twin.closed_loop import Run, run
from twin.design.tuning import TWIN_TUNING, thesis_dobc, twin_dobc, twin_pid
from twin.disturbance import Disturbance
from twin.io import plot_stroke, pyplot, run_each, save_figure, time_label, write_results
from twin.metrics import change_text, peak_ratios, results, worse_signals
from twin.recording import write_recording

SCENE = "hand_unit_x"
NAME = "testbed_pid_vs_dobc"
#: the controllers the recording and the figure show
SHOWN = ("open_loop", "pid", "dobc")
#: the console shows Table 4.2's ratios at this many of the largest open-loop peaks (``results.json``: all)
SHOWN_PEAKS = 5
#: no ratio is printed for an open-loop peak below this share of the largest: a ratio to a near-zero peak
#: (a local extremum close to the rest position) is large whatever the controller does
RATIO_FLOOR_SHARE = 0.1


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


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, gains: PIGains | None = None,
          progress: bool = True) -> Result:
    """Open loop and the four controllers on ``dist``; ``gains`` replaces the twin-tuned PI gains; ``progress``:
    a bar over the runs. Partial results go to ``out / "results.json"`` if a run is stopped."""
    info = {"scene": SCENE, "disturbance": dist.source, "record_start_s": dist.record_start_s}
    runs = run_each(
        {"open_loop": lambda: run(model, dist.current_a, None, pose_every=100),
         **{name: (lambda c=c, name=name: run(model, dist.current_a, c, pose_every=100 if name == "dobc" else None))
            for name, c in controllers(model, gains).items()}}, out, info, progress=progress)
    ol = runs["open_loop"].hand_unit[:, 0]
    threshold = THRESHOLD_SHARE * float(np.max(np.abs(ol)))
    table = peak_ratios(runs["open_loop"].t, ol, {k: runs[k].hand_unit[:, 0] for k in ("pid", "dobc")})
    within = {k: bool(np.max(np.abs(runs[k].hand_unit[:, 0])) <= threshold) for k in ("pid", "dobc")}
    recipes = {k: results(runs, k)["metrics"] for k in ("pid_thesis", "dobc_thesis")}
    res = results(runs, "dobc", extra={**info, "table_4_2": table, "threshold_30_percent_m": threshold,
                                       "within_threshold": within, "pid_metrics": results(runs, "pid")["metrics"],
                                       "thesis_recipe_metrics": recipes, "tuning": asdict(TWIN_TUNING),
                                       "thesis": dict(TESTBED_RESULTS),
                                       "gains_si": None if gains is None else asdict(gains)})
    res["worse_than_open_loop"] = {"pid": worse_signals(res["pid_metrics"]), "dobc": worse_signals(res["metrics"])}
    return Result(model, runs, threshold, res)


def save(s: Result, out: Path, full_rate: bool = False) -> None:
    """``recording.rrd`` (every run ``results.json`` reports; ``full_rate``: every sample),
    ``testbed_pid_vs_dobc.png`` and ``results.json`` into ``out``."""
    write_recording(out / "recording.rrd", s.runs, title=NAME, model=s.model, poses=s.runs["dobc"].extra["poses"],
                    full_rate=full_rate)
    save_figure(figure(s.runs, s.threshold_m, scene_actuator(s.model, "x")["stroke_m"],
                       s.results.get("record_start_s", 0.0), title=f"{NAME} on {SCENE}: {s.results['disturbance']}"),
                out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def shown_peaks(table: list[dict]) -> list[tuple[int, dict]]:
    """The :data:`SHOWN_PEAKS` largest open-loop peaks of Table 4.2, in time order, each with its 1-based row in
    ``table`` (``results.json``'s ``table_4_2``)."""
    largest = sorted(range(len(table)), key=lambda k: -abs(table[k]["open_loop_m"]))[:SHOWN_PEAKS]
    return [(k + 1, table[k]) for k in sorted(largest)]


def ratio_text(row: dict, name: str, floor_m: float) -> str:
    """Controller ``name``'s Table 4.2 ratio at ``row``, or why there is none (open-loop peak below ``floor_m``
    [m])."""
    if abs(row["open_loop_m"]) < floor_m:
        return f"n/a (peak < {floor_m * 1e6:.0f} um)"
    return f"{row[f'{name}_ratio']:.3f}"


def print_summary(s: Result) -> None:
    """Table 4.2 at the largest open-loop peaks, then each controller's largest peak, its change, end-stop hits
    and threshold verdict beside the thesis'."""
    res = s.results
    share = f"{100 * THRESHOLD_SHARE:.0f} %"
    table = res["table_4_2"]
    floor = RATIO_FLOOR_SHARE * max((abs(r["open_loop_m"]) for r in table), default=0.0)
    print(f"Table 4.2 (controlled / open-loop peak) at the {min(SHOWN_PEAKS, len(table))} largest of {len(table)} "
          "open-loop peaks (all in results.json)")
    print(f"{'peak':>4} {'t [s]':>6} {'open [um]':>10} {'PID [um]':>9} {'DOBC [um]':>10} {'PID ratio':>10} "
          f"{'DOBC ratio':>11}")
    for k, r in shown_peaks(table):
        print(f"{k:>4} {r['t_s']:>6.2f} {r['open_loop_m'] * 1e6:>10.1f} {r['pid_m'] * 1e6:>9.1f} "
              f"{r['dobc_m'] * 1e6:>10.1f} {ratio_text(r, 'pid', floor):>10} {ratio_text(r, 'dobc', floor):>11}")
    print("largest hand-unit peak, twin vs thesis (change vs open loop, negative: smaller)")
    print(f"{'':<22} {'open [um]':>9} {'closed [um]':>11} {'change':>7} {'end-stop hits':>13}  within {share}")
    for name in ("pid", "dobc", "pid_thesis", "dobc_thesis"):
        m = {"dobc": res["metrics"], "pid": res["pid_metrics"]}.get(name) or res["thesis_recipe_metrics"][name]
        hu = m["hand_unit_x"]
        hit = res["within_threshold"].get(name)
        within = "-" if hit is None else "yes" if hit else "no"
        label = {"pid": "twin PID", "dobc": "twin DOBC", "pid_thesis": "thesis recipe PID",
                 "dobc_thesis": "thesis recipe DOBC"}[name]
        print(f"{label:<22} {hu['open_loop_peak'] * 1e6:>9.0f} {hu['closed_loop_peak'] * 1e6:>11.0f} "
              f"{change_text(hu['reduction']):>7} {m['end_stop_hits']:>13}  {within}")
    t = TESTBED_RESULTS
    for label, peak, red, within in (("thesis PID", t["pid_peak_um"], t["pid_reduction"], "-"),
                                     ("thesis DOBC", t["dobc_peak_um"], t["dobc_reduction"], "yes (always)")):
        print(f"{label:<22} {t['open_loop_peak_um']:>9g} {peak:>11g} {change_text(red):>7} {'-':>13}  {within}")
    # a peak made worse is said in words too: on a user's own record it is the first thing to know
    worse = [f"twin {name.upper()} {', '.join(w)}" for name, w in res.get("worse_than_open_loop", {}).items() if w]
    if worse:
        print(f"worse than open loop: {'; '.join(worse)}. A loop makes peaks worse where its linear loop amplifies "
              f"(`oht-twin run loop_sensitivity --scene {SCENE}` says where): below its cut, on slow motion its "
              "magnets cannot cancel and the stroke governor brakes them, and above it")


def figure(runs: dict, threshold_m: float, stroke_m: float, record_start_s: float = 0.0, title: str | None = None):
    """Hand-unit displacement of the open loop, double PI and DOBC, and the threshold band [um]; below, their
    magnet strokes against the end stops at +-``stroke_m`` [m]; the time axis says where the reference starts
    (``record_start_s`` [s]); ``title``: the scenario, scene and disturbance."""
    plt = pyplot()
    fig, (ax, ax_s) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, height_ratios=[3, 2])
    shown = {k: runs[k] for k in SHOWN}
    for (name, r), style in zip(shown.items(), ("k-", "r-", "y-")):
        ax.plot(r.t, r.hand_unit[:, 0] * 1e6, style, lw=0.9, label=name.replace("_", " "))
    ax.axhspan(-threshold_m * 1e6, threshold_m * 1e6, color="b", alpha=0.12,
               label=f"{100 * THRESHOLD_SHARE:.0f} % of the open-loop peak")
    ax.set_ylabel("x_HU [um]")
    # above the axes: inside, any corner may hold the largest peak of some reference
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=4, frameon=False)
    plot_stroke(ax_s, shown, 0, stroke_m)
    ax_s.set_xlabel(time_label(record_start_s))
    for a in (ax, ax_s):
        a.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
