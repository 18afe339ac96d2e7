"""The FOUP as the thesis measured it: open-loop FOUP / hand-unit ratios, the FOUP pulse's width and the DOBC's
reductions, beside Figures 4-9, 4-11, 4-12 and eq 5.1.

For each thesis figure (its scene; Figure 4-11: both stingers on, only the X actuation VCA disturbs) and each
reference kind and seed, the current that reproduces the reference (ILC, cached) is played open loop and under
the shipped twin DOBC (:func:`twin.design.tuning.twin_dobc`). Per axis:

- ``ratio_per_s2``: open-loop FOUP acceleration peak over hand-unit displacement peak [1/s^2], the number the
  thesis' figures give (Figure 4-12 X: 6.11 m/s^2 / 816.25 um = 7.5e3);
- ``rigid_ratio_per_s2``: the hand unit's own acceleration peak over its displacement peak, what a FOUP bolted
  to the hand unit would show: a clamp that isolates stays below it, so a thesis ratio above it cannot come from
  a stiffer or softer clamp on that reference;
- ``pulse_width_s``: the open-loop FOUP peak's width as a half sine (:func:`twin.metrics.pulse_width_s`; eq 5.1:
  19.8 ms);
- ``hand_unit_reduction`` / ``foup_reduction``: 1 - closed/open of the peaks under the DOBC.

Per figure, axis and kind: the median and range over seeds beside the thesis' value, and whether the median
lies within :data:`GOAL_TOLERANCE` of it. The seeds are never used to set a parameter: the clamp's ends are
derived (:mod:`twin.calibrate`), so every seed is held out.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.constants import FOUP_FIGURES, FOUP_PULSE_WIDTH_S
from sysid.progress import progress_bar
from twin.clamp_stroke import clamp_axes, read_stop
from twin.closed_loop import run
from twin.design.tuning import twin_dobc
from twin.io import pyplot, save_figure, write_results
from twin.metrics import change_pct, change_text, peaks, pulse_width_s, reductions

NAME = "foup_fidelity"
#: how far from the thesis' value a median may lie and still meet the goal (relative)
GOAL_TOLERANCE = 0.30
#: the FOUP pulse the thesis shows (eq 5.1) lives in Figure 4-12's X axis
PULSE_FIGURE = ("4-12", "x")


@dataclass
class Result:
    """``results`` (results.json) and the per-seed rows behind it."""

    results: dict


def thesis_numbers() -> dict:
    """Per figure and axis: the thesis' ratio [1/s^2], hand-unit and FOUP reductions (and the pulse width [s]
    where eq 5.1 gives it)."""
    out = {}
    for fig, spec in FOUP_FIGURES.items():
        out[fig] = {}
        for a, v in spec["axes"].items():
            (hu_o, hu_c), (fa_o, fa_c) = v["hand_unit_m"], v["foup_acc_mps2"]
            out[fig][a] = {"ratio_per_s2": fa_o / hu_o, "hand_unit_reduction": 1 - hu_c / hu_o,
                           "foup_reduction": 1 - fa_c / fa_o,
                           "pulse_width_s": FOUP_PULSE_WIDTH_S if (fig, a) == PULSE_FIGURE else None}
    return out


def _rigid_ratio(t: np.ndarray, x: np.ndarray) -> float:
    """Hand-unit acceleration peak (second difference of the true position) over its displacement peak."""
    dt = float(t[1] - t[0])
    acc = np.diff(x, 2) / dt ** 2
    return float(np.max(np.abs(acc)) / np.max(np.abs(x)))


def judge(model: mujoco.MjModel, current: np.ndarray, axes: str, figure: str) -> dict:
    """One reference on one figure: per axis the open-loop ratio, rigid-FOUP ratio, pulse width and the DOBC's
    reductions (see the module docstring)."""
    cur = current.copy()
    if FOUP_FIGURES[figure]["x_only"]:
        cur[:, 1:] = 0.0
    open_loop = run(model, cur, None, axes=axes)
    closed = run(model, cur, twin_dobc(model, axes), axes=axes)
    po, red = peaks(open_loop), reductions(peaks(open_loop), peaks(closed))
    row = {}
    for i, a in enumerate(axes):
        if a not in FOUP_FIGURES[figure]["axes"]:
            continue
        hu_o, fa_o = po[f"hand_unit_{a}"], po[f"foup_acc_{a}"]
        row[a] = {"hand_unit_peak_m": hu_o, "foup_peak_mps2": fa_o, "ratio_per_s2": fa_o / hu_o,
                  "rigid_ratio_per_s2": _rigid_ratio(open_loop.t, open_loop.hand_unit[:, i]),
                  "pulse_width_s": pulse_width_s(open_loop.t, open_loop.foup_acc[:, i]),
                  "hand_unit_reduction": red[f"hand_unit_{a}"], "foup_reduction": red[f"foup_acc_{a}"],
                  "end_stop_hits": closed.end_stop_hits}
    return row


def summarize(rows: dict, thesis: dict) -> dict:
    """Median, min and max over the seeds of ``rows`` (seed -> axis values) per quantity, the thesis' value and
    the median's relative error to it."""
    out = {}
    for q in ("ratio_per_s2", "rigid_ratio_per_s2", "pulse_width_s", "hand_unit_reduction", "foup_reduction"):
        v = np.array([r[q] for r in rows.values()])
        entry = {"median": float(np.median(v)), "min": float(v.min()), "max": float(v.max())}
        target = thesis.get(q)
        if target is not None:
            entry["thesis"] = target
            if q in ("ratio_per_s2", "pulse_width_s"):
                entry["median_over_thesis"] = entry["median"] / target
                entry["within_goal"] = bool(abs(entry["median"] / target - 1.0) <= GOAL_TOLERANCE)
        out[q] = entry
    out["end_stop_hits_max"] = int(max(r["end_stop_hits"] for r in rows.values()))
    return out


def study(models: dict[str, mujoco.MjModel], inputs: dict, *, out: Path | None = None,
          progress: bool = True) -> Result:
    """Every figure on every input of ``inputs`` (scene -> kind -> seed label -> current (n, axes) [A]).

    ``models``: scene name -> its model (friction on). Partial results go to ``out / "results.json"`` after each
    input."""
    thesis = thesis_numbers()
    res: dict = {"goal_tolerance": GOAL_TOLERANCE, "thesis": thesis, "clamp_stops": {}, "figures": {},
                 "summary": {}, "partial": True}
    for scene, model in models.items():
        stops = {a: read_stop(model, a) for a in clamp_axes(model)}
        res["clamp_stops"][scene] = {a: None if stop is None else vars(stop) for a, stop in stops.items()}
    todo = [(fig, kind, label) for fig, spec in FOUP_FIGURES.items() if spec["scene"] in inputs
            for kind, per in inputs[spec["scene"]].items() for label in per]
    bar = progress_bar(total=len(todo), desc=NAME, unit="run", enabled=progress)
    try:
        for fig, kind, label in todo:
            scene = FOUP_FIGURES[fig]["scene"]
            model = models[scene]
            axes = "xy" if inputs[scene][kind][label].shape[1] == 2 else "x"
            per_fig = res["figures"].setdefault(fig, {"scene": scene, "x_only": FOUP_FIGURES[fig]["x_only"],
                                                      "kinds": {}})
            per_fig["kinds"].setdefault(kind, {})[label] = judge(model, inputs[scene][kind][label], axes, fig)
            bar.update()
            if out is not None:
                write_results(out / "results.json", res)
    finally:
        bar.close()
    for fig, per_fig in res["figures"].items():
        res["summary"][fig] = {}
        for a in FOUP_FIGURES[fig]["axes"]:
            res["summary"][fig][a] = {kind: summarize({s: r[a] for s, r in rows.items()}, thesis[fig][a])
                                      for kind, rows in per_fig["kinds"].items()}
    res["goal"] = {f"{fig} {a} {kind}": {q: s[q]["within_goal"] for q in ("ratio_per_s2", "pulse_width_s")
                                         if "within_goal" in s[q]}
                   for fig, per_axis in res["summary"].items() for a, per_kind in per_axis.items()
                   for kind, s in per_kind.items()}
    res["partial"] = False
    return Result(res)


def save(s: Result, out: Path) -> None:
    """``results.json`` and ``foup_fidelity.png`` into ``out``."""
    save_figure(figure(s), out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Per figure, axis and kind: the twin's median [range] beside the thesis'; the DOBC's peak changes vs open
    loop (negative: smaller)."""
    summ = s.results["summary"]
    print(f"{'figure':<7}{'axis':<5}{'kind':<13}{'FOUP/HU [1/s^2]':>22}{'thesis':>9}{'rigid FOUP':>12}"
          f"{'pulse [ms]':>12}{'HU chg':>9}{'FOUP chg':>10}  thesis HU / FOUP")
    for fig, per_axis in summ.items():
        for a, per_kind in per_axis.items():
            th = s.results["thesis"][fig][a]
            for kind, q in per_kind.items():
                r = q["ratio_per_s2"]
                # ratios of tens to thousands per s^2: whole numbers, one format throughout
                print(f"{fig:<7}{a:<5}{kind:<13}{r['median']:>9.0f} [{r['min']:.0f}, {r['max']:.0f}]"
                      f"{th['ratio_per_s2']:>9.0f}{q['rigid_ratio_per_s2']['median']:>12.0f}"
                      f"{q['pulse_width_s']['median'] * 1e3:>12.1f}{change_text(q['hand_unit_reduction']['median']):>9}"
                      f"{change_text(q['foup_reduction']['median']):>10}  {change_text(th['hand_unit_reduction'])} / "
                      f"{change_text(th['foup_reduction'])}")
    print(f"pulse width: thesis (eq 5.1, Figure 4-12 X) {FOUP_PULSE_WIDTH_S * 1e3:.1f} ms; "
          f"goal: medians within +-{100 * GOAL_TOLERANCE:.0f} % of the thesis")


def figure(s: Result):
    """Left: open-loop FOUP / hand-unit ratio per figure and axis, each kind's seeds beside the thesis' value
    and the rigid-FOUP ratio. Right: hand-unit against FOUP peak change under the DOBC, twin seeds and thesis."""
    plt = pyplot()
    res = s.results
    fig, (ax_r, ax_d) = plt.subplots(1, 2, figsize=(12, 4.6))
    cases = [(f, a) for f, per_axis in res["summary"].items() for a in per_axis]
    kinds = sorted({k for f, a in cases for k in res["summary"][f][a]})
    colors = dict(zip(kinds, ("tab:blue", "tab:orange", "tab:green", "tab:purple")))
    for i, (f, a) in enumerate(cases):
        ax_r.plot([i - 0.35, i + 0.35], [res["thesis"][f][a]["ratio_per_s2"]] * 2, "k-", lw=2.5,
                  label="thesis" if i == 0 else None)
        for j, kind in enumerate(kinds):
            rows = res["figures"][f]["kinds"].get(kind, {})
            x = i + (j - (len(kinds) - 1) / 2) * 0.22
            vals = [r[a]["ratio_per_s2"] for r in rows.values()]
            rigid = [r[a]["rigid_ratio_per_s2"] for r in rows.values()]
            ax_r.plot([x] * len(vals), vals, "o", color=colors[kind], ms=5, label=kind if i == 0 else None)
            ax_r.plot([x] * len(rigid), rigid, "_", color=colors[kind], ms=12, mew=1.5,
                      label=f"{kind}: rigid FOUP" if i == 0 else None)
            hu = [change_pct(r[a]["hand_unit_reduction"]) for r in rows.values()]
            fo = [change_pct(r[a]["foup_reduction"]) for r in rows.values()]
            ax_d.plot(hu, fo, "o", color=colors[kind], ms=5, alpha=0.8,
                      label=kind if i == 0 else None)
        th = res["thesis"][f][a]
        th_change = (change_pct(th["hand_unit_reduction"]), change_pct(th["foup_reduction"]))
        ax_d.plot(*th_change, "k*", ms=12, label="thesis" if i == 0 else None)
        ax_d.annotate(f"{f} {a}", th_change, fontsize=8,
                      xytext=(4, 4), textcoords="offset points")
    ax_r.set_yscale("log")
    ax_r.set_xticks(range(len(cases)), [f"Fig {f} {a}" for f, a in cases])
    ax_r.set_ylabel("open-loop FOUP peak / hand-unit peak [1/s^2]")
    ax_r.set_title("FOUP acceleration per hand-unit displacement (dots: seeds)", fontsize=10)
    # below the axes: inside, every corner holds some figure's seeds
    ax_r.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, frameon=False)
    lim = [-100, 20]
    ax_d.plot(lim, lim, ":", color="0.5", lw=1)
    ax_d.set_xlabel("hand-unit peak change under the DOBC [%] (negative: smaller)")
    ax_d.set_ylabel("FOUP peak change under the DOBC [%]")
    ax_d.set_title("DOBC: hand unit against FOUP (dotted: equal change)", fontsize=10)
    ax_d.legend(fontsize=7)
    for ax in (ax_r, ax_d):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
