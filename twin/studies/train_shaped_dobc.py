"""Train the shaped DOBC's cancellation filter by LP on the twin, then judge it against the twin DOBC.

The filter is the best causal filter of its family for the FOUP peak within the stroke
(:func:`twin.design.shaping.train`) on the training references; it is written to ``shaped_dobc_filter.json``
with the references and the control VCA it was trained for (:mod:`twin.design.filters`), run beside the open
loop and the twin DOBC on the main reference (``runs`` and ``metrics``), and judged on the training and the
test references (:func:`twin.studies.judge_shaped_dobc.judge`). Optionally, the LP's optimum if the
disturbance estimate were known ahead (:func:`twin.design.shaping.preview_study`: non-causal, LP only).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from controllers.shaped_dobc import CancellationFilter
from twin.actuator import Actuator, resized, scene_actuator
from twin.closed_loop import Run, run
from twin.design import shaping
from twin.design.filters import write_filter
from twin.design.tuning import SHAPED_TUNING, twin_dobc, twin_shaped_dobc
from twin.disturbance import Disturbance, DisturbancePlan
from twin.errors import InputError
from twin.io import partial_on_stop, pyplot, run_each, save_figure, write_results
from twin.metrics import change_text, results
from twin.studies.judge_shaped_dobc import judge


@dataclass
class Result:
    """The trained filter (:class:`twin.design.shaping.Training`), the main reference's runs (``open_loop``,
    ``dobc``, ``shaped_dobc``), the judgement of every reference and ``results.json``'s content."""

    training: shaping.Training
    runs: dict[str, Run]
    judgement: dict
    results: dict


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, training: dict[str, DisturbancePlan],
          tested: dict[str, DisturbancePlan], main_name: str, scene: str, actuator: Actuator | None = None,
          pole_hz: tuple[float, ...] = shaping.DEFAULT_POLES_HZ, sizes: tuple[int, ...] = shaping.DEFAULT_SIZES,
          iterations: int = 2, stroke_share: float = shaping.STROKE_SHARE, previews_s: tuple[float, ...] = (),
          progress: bool = True) -> Result:
    """Train a filter on ``training`` (name -> planned disturbance, learnt here by ILC where needed) for
    ``model`` resized to ``actuator`` (None: the scene's own control VCA), write it to
    ``out / "shaped_dobc_filter.json"``, run it on ``dist`` (named ``main_name``) and judge it there, on the
    training references and on ``tested``.

    Parameters
    ----------
    pole_hz, sizes : tuple
        The filter family: poles of its Laguerre networks [Hz] and states of each.
    iterations : int
        LP reruns around the last filter (>= 0).
    stroke_share : float
        Share of the stroke the LP may plan to use, in (0, 1].
    previews_s : tuple of float
        Also the LP's optimum with the estimate known this far ahead [s], each in (0, 0.5] (none: skipped).
    scene : str
        Recorded in the results and the filter file: the scene asked for.
    out : Path
        Where the filter file and, if a run is stopped, partial results go.
    """
    if any(not (0 < p <= shaping.MAX_PREVIEW_S) for p in previews_s):
        raise InputError(f"preview times {previews_s} s must be in (0, {shaping.MAX_PREVIEW_S}]")
    if actuator is not None:
        model = resized(model, actuator)
    axes = dist.axes
    trained_for = scene_actuator(model, axes[0])
    info = {"scene": scene, "disturbance": dist.source, "actuator": trained_for, "training": list(training),
            "tested": list(tested), "stroke_share": stroke_share,
            "tuning": {"centring_hz": SHAPED_TUNING.centring_hz, "q_rad_s": SHAPED_TUNING.q_rad_s}}
    with partial_on_stop(out / "results.json", "training the shaped DOBC", lambda: info):
        train_dist = {name: plan.realize(progress=progress).current_a for name, plan in training.items()}
        trained = shaping.train(model, train_dist, axes=axes, pole_hz=pole_hz, sizes=sizes, iterations=iterations,
                                stroke_share=stroke_share, progress=progress)
    write_filter(out / "shaped_dobc_filter.json", trained.shaping,
                 {"scene": scene, "training": list(training), "stroke_share": stroke_share, "actuator": trained_for})
    runs = run_each({
        "open_loop": lambda: run(model, dist.current_a, None, axes=axes),
        "dobc": lambda: run(model, dist.current_a, twin_dobc(model, axes), axes=axes),
        "shaped_dobc": lambda: run(model, dist.current_a, twin_shaped_dobc(model, axes, trained.shaping),
                                   axes=axes)}, out, info)
    judged = {main_name: dist.current_a,
              **{name: plan.realize(progress=progress).current_a for name, plan in tested.items()}}
    judgement = judge(model, {**train_dist, **judged}, trained.shaping, axes, trained_on=list(training),
                      open_peaks=trained.open_peaks)
    extra = {**info, **trained.report(), "judged": judgement}
    if previews_s:
        extra["preview_study"] = shaping.preview_study(model, train_dist, trained.shaping, axes=axes,
                                                       previews_s=previews_s, stroke_share=stroke_share,
                                                       progress=progress, open_peaks=trained.open_peaks)
    return Result(trained, runs, judgement, results(runs, "shaped_dobc", extra=extra))


def save(s: Result, out: Path) -> None:
    """``train_shaped_dobc.png`` and ``results.json`` into ``out`` (the filter file is written by :func:`study`,
    as soon as it is trained)."""
    save_figure(figure(s.training.shaping, s.runs), out / "train_shaped_dobc.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """The judgement table (:func:`print_judgement`) and, if asked for, the LP's optimum per preview."""
    print_judgement(s.judgement, s.results)
    for ms, v in s.results.get("preview_study", {}).get("lp_worst_reduction_by_preview_ms", {}).items():
        print(f"LP optimum with the estimate known {ms} ms ahead: worst FOUP peak change {change_text(v, 1)}"
              + (" (causal: the filter's own family)" if float(ms) == 0 else " (non-causal)"))


def print_judgement(judgement: dict, res: dict) -> None:
    """Per reference, trained or unseen, each controller's FOUP peak change vs open loop per axis (negative:
    smaller) and end-stop hits; then the LP's last predicted worst change over the training references
    (``res["iterations"]``)."""
    print(f"{'reference':<22}{'':>8}{'DOBC x':>9}{'y':>9}{'hits':>6}{'shaped x':>10}{'y':>9}{'hits':>6}"
          "  (FOUP peak change vs open loop)")
    for name, e in judgement["references"].items():
        s = e["shaped_dobc"]
        d = e.get("dobc", {"reduction": {}, "end_stop_hits": "-"})
        print(f"{name[-22:]:<22}{'trained' if e['trained_on'] else 'unseen':>8}"
              f"{change_text(d['reduction'].get('x'), 1):>9}{change_text(d['reduction'].get('y'), 1):>9}"
              f"{d['end_stop_hits']:>6}{change_text(s['reduction'].get('x'), 1):>10}"
              f"{change_text(s['reduction'].get('y'), 1):>9}{s['end_stop_hits']:>6}")
    last = res["iterations"][-1]
    print("LP: worst predicted FOUP peak change over the training references "
          f"{change_text(last['lp_predicted_reduction'], 1)}")


def figure(shaping_filter: CancellationFilter, runs: dict):
    """|W(f)| and its phase per axis, and the judged reference's FOUP acceleration (open loop, DOBC, shaped)."""
    plt = pyplot()
    f = np.logspace(-1, np.log10(200.0), 400)
    w = shaping_filter.frequency_response(f)
    axes = runs["open_loop"].axes
    fig, grid = plt.subplots(2, 1 + len(axes), figsize=(5 * (1 + len(axes)), 6.5), squeeze=False)
    for i, a in enumerate(axes):
        grid[0, 0].semilogx(f, np.abs(w[i]), label=f"{a}")
        grid[1, 0].semilogx(f, np.degrees(np.angle(w[i])), label=f"{a}")
        for name, style in (("open_loop", "k-"), ("dobc", "r-"), ("shaped_dobc", "b-")):
            r = runs[name]
            grid[0, 1 + i].plot(r.t, r.foup_acc[:, i], style, lw=0.6, label=name.replace("_", " "))
            grid[1, 1 + i].plot(r.t, 1e3 * r.moving_mass[:, i], style, lw=0.6, label=name.replace("_", " "))
        grid[0, 1 + i].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        grid[1, 1 + i].set_ylabel(f"stroke {a} [mm]")
        grid[1, 1 + i].set_xlabel("t [s]")
        grid[0, 1 + i].legend(fontsize=7, loc="upper right")
    grid[0, 0].set_ylabel("|W| (share of the estimate cancelled)")
    grid[1, 0].set_ylabel("phase W [deg]")
    grid[1, 0].set_xlabel("f [Hz]")
    grid[0, 0].legend()
    for g in grid.flat:
        g.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
