"""Open loop against the DOBC on a FOUP scene: what ``foup_x_dobc``, ``foup_xy_x_only`` and ``foup_xy_dobc``
share (Figures 4-9, 4-11, 4-12).

The main controller ``dobc`` is the twin-tuned DOBC (:func:`twin.design.tuning.twin_dobc`, Tustin);
``dobc_thesis`` is the thesis' recipe as printed (eq 4.7's corner, ZOH, its gains), run on the same
disturbance.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco

from controllers.constants import FOUP_FIGURES, OBSERVER_Q_FOUP_RAD_S
from controllers.dobc import PIGains
from twin.actuator import scene_actuator
from twin.closed_loop import Run, run
from twin.design.tuning import TWIN_TUNING, thesis_dobc, twin_dobc
from twin.disturbance import Disturbance
from twin.io import plot_stroke, pyplot, run_each, save_figure, time_label, write_results
from twin.learn_disturbance import authority_text
from twin.metrics import change_text, clamp_text, reduction, results, worse_signals
from twin.recording import write_recording


@dataclass
class Result:
    """The runs (``open_loop``, ``dobc``, ``dobc_thesis``) and ``results.json``'s content."""

    name: str
    model: mujoco.MjModel
    runs: dict[str, Run]
    results: dict


def controllers_for_gains(model: mujoco.MjModel, gains: PIGains) -> dict:
    """The controllers whose PI gains a user may replace (each checked stable before any run)."""
    return {"dobc": twin_dobc(model, "x", gains=gains)}


def thesis_peaks(figure: str) -> dict:
    """The thesis' open- and closed-loop peaks of one FOUP figure (:data:`controllers.constants.FOUP_FIGURES`,
    section 4.3) per contract signal, as the twin's metrics hold theirs: ``{"hand_unit_x": {"open_loop_peak",
    "closed_loop_peak", "reduction"}, ...}`` [m, m/s^2, 1], with ``figure``."""
    out = {"figure": figure}
    for a, peaks in FOUP_FIGURES[figure]["axes"].items():
        for sig, (o, c) in ((f"hand_unit_{a}", peaks["hand_unit_m"]), (f"foup_acc_{a}", peaks["foup_acc_mps2"])):
            out[sig] = {"open_loop_peak": o, "closed_loop_peak": c, "reduction": reduction(o, c)}
    return out


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, scene: str, name: str, figure: str,
          x_only: bool = False, gains: PIGains | None = None, q_rad_s: float = OBSERVER_Q_FOUP_RAD_S,
          method: str = "zoh", progress: bool = True) -> Result:
    """Open loop, twin DOBC and the thesis' recipe on ``dist``; ``x_only``: both stingers connected, only the
    X actuation VCA disturbs (Figure 4-11). A two-axis disturbance whose Y current is zero (an X-only record or
    current) is that experiment too: the results say ``x_only`` and compare with Figure 4-11 in place of 4-12.
    ``gains`` replaces the twin DOBC's PI gains; ``progress``: a bar over the runs. Partial results go to
    ``out / "results.json"`` if a run is stopped."""
    current = dist.current_a.copy()
    if x_only:
        current[:, 1:] = 0.0
    # a disturbance of X alone (an X-only record or current on the two-axis scene) is Figure 4-11's experiment,
    # whichever scenario plays it
    x_alone = current.shape[1] > 1 and not current[:, 1:].any()
    if x_alone and figure == "4-12":
        figure = "4-11"
    info = {"scene": scene, "disturbance": dist.source, "x_only": bool(x_alone), "record_start_s": dist.record_start_s}
    shares = None if dist.replay is None else dist.replay.get("record_displacement_band_shares")
    if shares is not None:  # a user's record (conditioned or learnt as it is): where its played motion sits
        info["record_displacement_band_shares"] = {
            "bands_hz": shares["bands_hz"],
            "axes": {a: v for a, v in shares["axes"].items() if not x_alone or a == "x"}}
    runs = run_each({
        "open_loop": lambda: run(model, current, None, axes=dist.axes, pose_every=100),
        "dobc": lambda: run(model, current, twin_dobc(model, dist.axes, gains=gains), axes=dist.axes,
                            pose_every=100),
        "dobc_thesis": lambda: run(model, current, thesis_dobc(model, dist.axes, q_rad_s, method), axes=dist.axes)},
        out, info, progress=progress)
    res = results(runs, "dobc", extra={
        **info,
        "observer": {"method": "tustin", "q_rad_s": TWIN_TUNING.q_rad_s, "thesis_method": method,
                     "thesis_q_rad_s": q_rad_s},
        "tuning": asdict(TWIN_TUNING), "gains_si": None if gains is None else asdict(gains),
        "thesis_recipe_metrics": results(runs, "dobc_thesis")["metrics"],
        "thesis": thesis_peaks(figure)})
    res["worse_than_open_loop"] = worse_signals(res["metrics"])
    return Result(name, model, runs, res)


def save(s: Result, out: Path, full_rate: bool = False) -> None:
    """``recording.rrd`` (every run ``results.json`` reports; ``full_rate``: every sample), ``<name>.png`` and
    ``results.json`` into ``out``."""
    write_recording(out / "recording.rrd", s.runs, title=s.name, model=s.model, poses=s.runs["dobc"].extra["poses"],
                    full_rate=full_rate)
    shown = {k: s.runs[k] for k in ("open_loop", "dobc")}
    save_figure(figure(shown, s.runs["open_loop"].axes, scene_actuator(s.model, "x")["stroke_m"],
                       title=f"{s.name}: {s.results['disturbance']}",
                       record_start_s=s.results.get("record_start_s", 0.0)),
                out / f"{s.name}.png")
    write_results(out / "results.json", s.results)


def _thesis_text(peaks: dict | None, scale: float, unit: str) -> str:
    """``773.75 -> 352.5 um (-54 %)``: the thesis' peaks as section 4.3 prints them ('' for a signal it has not)."""
    if peaks is None:
        return ""
    return (f"{peaks['open_loop_peak'] * scale:g} -> {peaks['closed_loop_peak'] * scale:g} {unit} "
            f"({change_text(peaks['reduction'])})")


def print_summary(s: Result) -> None:
    """The summary table: open loop, twin DOBC, thesis recipe, beside the thesis' numbers."""
    res = s.results
    th, thesis = res["thesis_recipe_metrics"], res["thesis"]
    # on a user's record the thesis' numbers are still those of the testbed on the thesis' own record
    own = "thesis (on its own record)" if "record_displacement_band_shares" in res else "thesis"
    print(f"{'signal':<14} {'open loop':>15} {'DOBC':>15} {'change':>8} {'thesis recipe':>14}   {own}")
    for sig, m in res["metrics"].items():
        if isinstance(m, dict):
            # um to the hundredth; an acceleration to three digits (a nearly still axis reads 0.0091, not 0.01)
            scale, unit, form = (1e6, "um", ".2f") if sig.startswith("hand_unit") else (1.0, "m/s^2", ".3g")
            opened = f"{m['open_loop_peak'] * scale:{form}} {unit}"
            closed = f"{m['closed_loop_peak'] * scale:{form}} {unit}"
            print(f"{sig:<14} {opened:>15} {closed:>15} {change_text(m['reduction']):>8} "
                  f"{change_text(th[sig]['reduction']):>14}   {_thesis_text(thesis.get(sig), scale, unit)}")
    m = res["metrics"]
    print(f"end-stop hits {m['end_stop_hits']} (thesis recipe {th['end_stop_hits']}), saturated "
          f"{100 * m['saturation_fraction']:.0f} % of samples (thesis recipe {100 * th['saturation_fraction']:.0f} %)")
    # where the open loop bumps the clamp's ends, part of a FOUP reduction is keeping the FOUP off them
    clamp = clamp_text(res.get("foup_clamp"),
                       {"open_loop": "open loop", "dobc": "DOBC", "dobc_thesis": "thesis recipe"})
    if clamp is not None:
        print(clamp)
    # a peak made worse is said in words too: on a user's own record it is the first thing to know
    worse = res.get("worse_than_open_loop", worse_signals(m))
    if worse:
        where = authority_text(res.get("record_displacement_band_shares"))
        record = "" if where is None else (f"; {where}. `oht-twin run robustness_families --record CSV` judges every "
                                           "shipped controller on the record (none does no harm on every record)")
        print(f"worse than open loop: {', '.join(worse)}. A loop makes peaks worse where its linear loop amplifies "
              "(`oht-twin run loop_sensitivity`): below its 5-15 Hz cut, on slow motion its magnets cannot cancel "
              "and the stroke governor brakes them, and above it, where the hand unit's ratio reaches 1.2-1.7x at "
              f"18-40 Hz and the loop fills the FOUP's transmission zeros near 30 Hz (docs/robustness_families.md "
              f"measures where){record}")


def figure(runs: dict, axes: str, stroke_m: float, title: str | None = None, record_start_s: float = 0.0):
    """Hand-unit displacement, FOUP acceleration and magnet stroke (against its end stops at +-``stroke_m``
    [m]) per axis, open loop and DOBC, under ``title`` (the scenario and its disturbance); the time axis says
    where the reference starts (``record_start_s`` [s])."""
    plt = pyplot()
    fig, grid = plt.subplots(len(axes), 3, figsize=(15, 3.0 * len(axes)), squeeze=False)
    for i, a in enumerate(axes):
        for (name, r), style in zip(runs.items(), ("k-", "r-")):
            grid[i, 0].plot(r.t, r.hand_unit[:, i] * 1e6, style, lw=0.8, label=name.replace("_", " "))
            grid[i, 1].plot(r.t, r.foup_acc[:, i], style, lw=0.8, label=name.replace("_", " "))
        plot_stroke(grid[i, 2], runs, i, stroke_m)
        grid[i, 0].set_ylabel(f"x_HU,{a} [um]")
        grid[i, 1].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        for ax in grid[i]:
            ax.grid(True, alpha=0.3)
    grid[0, 0].legend(fontsize=8)
    for ax in grid[-1]:
        ax.set_xlabel(time_label(record_start_s))
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
