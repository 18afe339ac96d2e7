"""The shaped DOBC against the twin DOBC on many references its filter was not trained on.

Per reference: each controller's FOUP peak reduction per axis, end-stop hits and stroke peak; over the
references the filter was not trained on (:func:`summarize`): the worst-axis reduction's worst, median and
mean, how many references reach :data:`GOAL_REDUCTION` in every axis, the end-stop hits. A reference the
filter file names as its training is run with the shaped DOBC only and left out of the summary. The judged
main reference also gets the contract's open loop / DOBC / shaped DOBC runs (``runs`` and ``metrics``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.shaped_dobc import CancellationFilter
from sysid.progress import progress_bar
from twin.actuator import Actuator, describe, resized, scene_actuator
from twin.clamp_stroke import on_clamp_ends, open_loop_clamp
from twin.closed_loop import Run, run
from twin.design.tuning import twin_dobc, twin_shaped_dobc
from twin.disturbance import Disturbance, DisturbancePlan
from twin.io import partial_on_stop, pyplot, run_each, save_figure, write_results
from twin.metrics import change_pct, change_text, reduction, results

#: the project's goal: this FOUP peak reduction in both axes on references the controller was not tuned on
GOAL_REDUCTION = 0.6


@dataclass
class Result:
    """The main reference's runs (``open_loop``, ``dobc``, ``shaped_dobc``), the judgement of every reference
    (:func:`judge`), the control VCA judged on (:func:`twin.actuator.scene_actuator`) and ``results.json``'s
    content."""

    runs: dict[str, Run]
    judgement: dict
    actuator: dict
    results: dict


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, shaping: CancellationFilter,
          references: dict[str, DisturbancePlan], main_name: str, scene: str, filter_source: str = "",
          trained_on: list[str] = (), actuator: Actuator | None = None, progress: bool = True) -> Result:
    """Judge ``shaping`` on ``dist`` (named ``main_name``) and on ``references`` (name -> planned disturbance,
    learnt here by ILC where needed), on ``model`` resized to ``actuator`` (None: the scene's own control VCA).

    Parameters
    ----------
    shaping : controllers.shaped_dobc.CancellationFilter
        The filter, checked to fit the resized model (:func:`twin.design.filters.require_fit`).
    scene, filter_source : str
        Recorded in the results: the scene asked for, where the filter came from.
    trained_on : list of str
        The reference names the filter was trained on (the shaped DOBC only, out of the summary).
    out : Path
        Where partial results go if a run is stopped.
    """
    if actuator is not None:
        model = resized(model, actuator)
    axes = dist.axes
    info = {"scene": scene, "disturbance": dist.source, "actuator": scene_actuator(model, axes[0]),
            "shaped_dobc_filter": filter_source, "filter_trained_on": list(trained_on)}
    runs = run_each({
        "open_loop": lambda: run(model, dist.current_a, None, axes=axes),
        "dobc": lambda: run(model, dist.current_a, twin_dobc(model, axes), axes=axes),
        "shaped_dobc": lambda: run(model, dist.current_a, twin_shaped_dobc(model, axes, shaping), axes=axes)},
        out, info)
    with partial_on_stop(out / "results.json", "learning the references", lambda: info):
        currents = {main_name: dist.current_a}
        for name, plan in progress_bar(references.items(), desc="references (ILC)", unit="reference", enabled=progress):
            currents[name] = plan.realize().current_a
    judgement = judge(model, currents, shaping, axes, trained_on=trained_on, progress=progress)
    res = results(runs, "shaped_dobc", extra={**info, "judged": judgement})
    return Result(runs, judgement, info["actuator"], res)


def judge(model, disturbances: dict[str, np.ndarray], shaping: CancellationFilter, axes: str, *,
          trained_on: list[str] = (), progress: bool = False, open_peaks: dict | None = None) -> dict:
    """Twin DOBC and shaped DOBC on each of ``disturbances`` (the shaped one only on those in ``trained_on``):
    FOUP peak reduction per axis, end-stop hits, the FOUP's clamp impacts and stroke peak [m] per reference, and the
    open loop's clamp travel against the gap (``open_loop_clamp``, as :func:`twin.clamp_stroke.open_loop_clamp`
    gives it); over the references not in ``trained_on``: ``worst_untrained`` (the least reduction over axes and references, None
    if all were trained on), ``end_stop_hits_untrained``, ``open_loop_on_clamp_ends_untrained`` (how many drive the
    FOUP onto its clamp's ends open loop) and ``summary`` (:func:`summarize`). ``open_peaks`` (name ->
    open-loop FOUP peaks, e.g. :attr:`twin.design.shaping.Training.open_peaks`) spares those open loops."""
    per = {}
    for name, cur in progress_bar(disturbances.items(), desc="judging", unit="reference", enabled=progress):
        # whether the open loop bumps the FOUP's clamp ends: its FOUP peaks are then impacts, which a loop that
        # keeps the FOUP off its ends removes too. One open loop gives both its peaks and its clamp travel; where
        # the training's open loop is reused, the clamp travel takes a rollout of its own
        open_peak = (open_peaks or {}).get(name)
        if open_peak is None:
            opened = run(model, cur, None, axes=axes)
            open_peak, clamp = np.abs(opened.foup_acc).max(axis=0), opened.clamp_peaks()
        else:
            clamp = open_loop_clamp(model, cur, axes)
        entry = {"trained_on": name in trained_on, "open_loop_clamp": clamp}
        ctls = {"dobc": lambda: twin_dobc(model, axes), "shaped_dobc": lambda: twin_shaped_dobc(model, axes, shaping)}
        for label in (["shaped_dobc"] if entry["trained_on"] else ["dobc", "shaped_dobc"]):
            ctl = ctls[label]()
            r = run(model, cur, ctl, axes=axes)
            entry[label] = {"reduction": dict(zip(axes, reduction(open_peak, np.abs(r.foup_acc).max(axis=0)).tolist())),
                            "end_stop_hits": r.end_stop_hits, "clamp_impacts": r.clamp_impacts,
                            "stroke_peak_m": dict(zip(axes, np.abs(r.moving_mass).max(axis=0).tolist()))}
        per[name] = entry
    untrained = [e for e in per.values() if not e["trained_on"]]

    def worst(label):
        return min(min(e[label]["reduction"].values()) for e in untrained) if untrained else None

    labels = ("dobc", "shaped_dobc")
    return {"references": per, "worst_untrained": {k: worst(k) for k in labels},
            "open_loop_on_clamp_ends_untrained": sum(on_clamp_ends(e["open_loop_clamp"]) for e in untrained),
            "end_stop_hits_untrained": {k: sum(e[k]["end_stop_hits"] for e in untrained) for k in labels},
            "summary": {k: summarize(untrained, k) for k in labels} if untrained else None}


def summarize(entries: list[dict], label: str, goal: float = GOAL_REDUCTION) -> dict:
    """Over ``entries`` of :func:`judge` (one per reference), controller ``label``: the worst-axis reduction's
    worst / median / mean, each axis' median, how many references reach ``goal`` in every axis, end-stop
    hits (total, and on how many references), the largest stroke peak [m] and on how many references the FOUP
    still reaches its clamp's ends."""
    worst_axis = np.array([min(e[label]["reduction"].values()) for e in entries])
    axes = list(entries[0][label]["reduction"])
    hits = [e[label]["end_stop_hits"] for e in entries]
    return {"references": len(entries), "worst": float(worst_axis.min()), "median": float(np.median(worst_axis)),
            "mean": float(worst_axis.mean()),
            "median_by_axis": {a: float(np.median([e[label]["reduction"][a] for e in entries])) for a in axes},
            "goal": goal, "meeting_goal": int(np.sum(worst_axis >= goal)),
            "end_stop_hits": int(sum(hits)), "references_with_hits": int(sum(h > 0 for h in hits)),
            "stroke_peak_m": float(max(max(e[label]["stroke_peak_m"].values()) for e in entries)),
            "references_on_clamp_ends": int(sum(e[label].get("clamp_impacts", 0) > 0 for e in entries))}


def save(s: Result, out: Path) -> None:
    """``judge_shaped_dobc.png`` and ``results.json`` into ``out``."""
    save_figure(judgement_figure(s.judgement, s.actuator), out / "judge_shaped_dobc.png")
    write_results(out / "results.json", s.results)


def print_summary(judgement: dict) -> None:
    """One line per controller of ``judgement["summary"]`` (:func:`judge`): FOUP peak changes vs open loop
    (negative: smaller) of the worst axis, and per axis."""
    for label, sm in (judgement.get("summary") or {}).items():
        med = ", ".join(f"{a} {change_text(v, 1)}" for a, v in sm["median_by_axis"].items())
        print(f"{label:<12} {sm['references']} unseen references, FOUP peak change of the worst axis: worst "
              f"{change_text(sm['worst'], 1)}, median {change_text(sm['median'], 1)}, mean "
              f"{change_text(sm['mean'], 1)} (median per axis {med}); {sm['meeting_goal']} reach "
              f"{change_text(sm['goal'])} or less in every axis; end-stop hits "
              f"{sm['end_stop_hits']} on {sm['references_with_hits']} references; stroke peak "
              f"{1e3 * sm['stroke_peak_m']:.2f} mm; the FOUP on its clamp's ends on "
              f"{sm.get('references_on_clamp_ends', 0)} references")
    bumped, summary = judgement.get("open_loop_on_clamp_ends_untrained"), judgement.get("summary")
    if bumped and summary:
        print(f"open loop, {bumped} of {next(iter(summary.values()))['references']} unseen references drive the FOUP "
              f"onto its clamp ends: their open-loop FOUP peaks there are impacts, which a loop that keeps the FOUP "
              f"off its ends removes too")


def judgement_figure(judgement: dict, actuator: dict | None = None):
    """Per untrained reference, FOUP peak change vs open loop [%] of the twin DOBC and the shaped DOBC: worst
    axis (sorted, worst first, with the goal) and X against Y; references with end-stop hits circled. ``actuator``
    (:func:`twin.actuator.scene_actuator`) goes into the title."""
    plt = pyplot()
    entries = [e for e in judgement["references"].values() if not e["trained_on"]]
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.5))
    fig.suptitle(f"{len(entries)} references not trained on"
                 + (f"; control VCA: {describe(actuator)}" if actuator is not None else ""))
    if not entries:
        ax0.text(0.5, 0.5, "every reference was a training reference", ha="center", transform=ax0.transAxes)
        return fig
    for label, colour in (("dobc", "tab:red"), ("shaped_dobc", "tab:blue")):
        change = change_pct([list(e[label]["reduction"].values()) for e in entries])
        hits = np.array([e[label]["end_stop_hits"] > 0 for e in entries])
        worst = change.max(axis=1)  # the worst axis: the largest change
        order = np.argsort(-worst)
        ax0.plot(worst[order], "o-", color=colour, ms=3, lw=0.8, label=label.replace("_", " "))
        ax0.plot(np.flatnonzero(hits[order]), worst[order][hits[order]], "ko", mfc="none", ms=8)
        if change.shape[1] == 2:
            ax1.plot(change[:, 0], change[:, 1], "o", color=colour, ms=4, label=label.replace("_", " "))
            ax1.plot(change[hits, 0], change[hits, 1], "ko", mfc="none", ms=9)
    goal = change_pct(GOAL_REDUCTION)
    ax0.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {change_text(GOAL_REDUCTION)}")
    ax0.xaxis.set_major_locator(plt.MaxNLocator(integer=True))
    ax0.set_xlabel("reference (sorted per controller)")
    ax0.set_ylabel("FOUP peak change vs open loop,\nworst axis [%] (negative: smaller)")
    ax0.legend(fontsize=8, title="o: end-stop hits", title_fontsize=8)
    ax1.axvline(goal, color="k", ls="--", lw=0.8)
    ax1.axhline(goal, color="k", ls="--", lw=0.8)
    ax1.set_xlabel("X FOUP peak change [%]")
    ax1.set_ylabel("Y FOUP peak change [%]")
    ax1.legend(fontsize=8)
    for g in (ax0, ax1):
        g.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
