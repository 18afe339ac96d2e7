"""Actuator sizing (thesis future work 1, eq 5.1): which control VCA lets the twin reach a 70 % FOUP reduction.

A grid over peak force ``F``, half-stroke ``S`` and moving mass ``m`` of the control VCA (both axes the
same). Each point is the scene with that actuator (:func:`sized_model`: :func:`twin.actuator.with_actuator`,
which also settles the ``home`` rest again, since a heavier magnet stretches the hoist cables), driven by the
scenario's disturbance current, open loop and with the twin DOBC built on it
(:func:`twin.design.tuning.twin_dobc` reads stroke, current limit and moving mass from the scene: the
centring ``kp = m w^2``, the brake and the observer's lumped model follow the actuator; the remaining
settings, :class:`twin.design.tuning.TwinTuning`, were chosen for the thesis' actuator and are kept). Per
point: the reduction of every contract peak (against the open loop of the same hardware), end-stop hits, and
the momentum capacity ``P = sqrt(2 S m F)`` (eq 5.1). Along one-dimensional cuts through the thesis'
actuator (or on the whole grid) also the non-causal LP bound (:mod:`twin.studies.optimal_bound`): the best
reduction any controller of that actuator could reach.

"The smallest VCA that reaches 70 %" (:func:`smallest`): among the points with no end-stop hit whose worst
FOUP peak reduction over the axes is >= 70 % with the twin DOBC, the one of least momentum capacity
(eq 5.1, the thesis' own measure of an inertial actuator's size), ties broken by least ``F x m``.
"""
from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from controllers.constants import MOMENTUM_AVAILABLE_NS, MOMENTUM_NEEDED_NS
from sysid.progress import progress_bar
from twin import names
from twin.actuator import THESIS_ACTUATOR, Actuator, moved_mass_kg, with_actuator
from twin.closed_loop import Run, run
from twin.design.tuning import TWIN_TUNING, TwinTuning, twin_dobc
from twin.disturbance import Disturbance
from twin.errors import InputError
from twin.io import partial_on_stop, pyplot, save_figure, write_results
from twin.metrics import change_pct, change_text, peak_momentum, peaks, reduction, reductions, results
from twin.studies.optimal_bound import axis_bound, require_foup

#: grid names: the Actuator field and the factor from the grid's unit to SI
PARAMETERS = {"force_n": ("force_n", 1.0), "stroke_mm": ("stroke_m", 1e-3), "moving_mass_kg": ("moving_mass_kg", 1.0)}
#: default grid (in the grid's units): half, once and twice the thesis' VCA in each parameter
DEFAULT_GRID = {name: [f * (getattr(THESIS_ACTUATOR, field_name) / scale) for f in (0.5, 1.0, 2.0)]
                for name, (field_name, scale) in PARAMETERS.items()}
TARGET_REDUCTION = 0.70
#: LP step of the sweep's bound [s]: 10 ms (modes above 40 Hz kept as their static gain); measured on seed
#: 0, X, the thesis' VCA: 0.00404 m/s^2 against 0.00424 at the 5 ms default, 6 s against 41 s per axis
SIZING_BOUND_DT_S = 0.01
#: quiet time after the record for the bound (the plan must leave the magnet able to stop) [s]
TAIL_S = 0.5
#: where the LP bound runs: the cuts through the thesis' VCA, every grid point, or nowhere
BOUND_ON = ("cuts", "grid", "none")


def complete_grid(values: dict[str, list[float]]) -> dict[str, list[float]]:
    """The grid of ``values`` (grid name -> values in the grid's unit, :data:`PARAMETERS`): each name's values
    sorted, each once; a name left out keeps the thesis' value. Unknown names, non-finite or non-positive
    values raise ``InputError``."""
    grid: dict[str, list[float]] = {}
    for name, vals in values.items():
        if name not in PARAMETERS:
            raise InputError(f"actuator grid name {name!r} must be one of {', '.join(PARAMETERS)}")
        bad = [v for v in vals if not (np.isfinite(v) and v > 0)]
        if bad:
            raise InputError(f"actuator grid {name}: {bad[0]!r} is not a positive finite number")
        grid[name] = sorted(set(vals))
    for name in PARAMETERS:
        field_name, scale = PARAMETERS[name]
        grid.setdefault(name, [getattr(THESIS_ACTUATOR, field_name) / scale])
    return grid


def grid_actuators(grid: dict[str, list[float]]) -> list[Actuator]:
    """Every combination of the grid, and the thesis' actuator (added if the grid misses it)."""
    acts = [_actuator(dict(zip(PARAMETERS, combo))) for combo in itertools.product(*(grid[n] for n in PARAMETERS))]
    if THESIS_ACTUATOR not in acts:
        acts.append(THESIS_ACTUATOR)
    return acts


def cut_actuators(grid: dict[str, list[float]]) -> list[Actuator]:
    """The one-dimensional cuts of the grid through the thesis' actuator: each parameter over its grid
    values, the other two at the thesis' (the thesis' actuator once)."""
    acts = [THESIS_ACTUATOR]
    for name in PARAMETERS:
        for v in grid[name]:
            a = _actuator({name: v})
            if a not in acts:
                acts.append(a)
    return acts


def _actuator(values: dict[str, float]) -> Actuator:
    kw = {PARAMETERS[n][0]: v * PARAMETERS[n][1] for n, v in values.items()}
    return Actuator(**{**{k: getattr(THESIS_ACTUATOR, k) for k in ("force_n", "stroke_m", "moving_mass_kg")}, **kw})


def changed(act: Actuator, ref: Actuator = THESIS_ACTUATOR) -> str:
    """Which parameter ``act`` changes from ``ref``: "thesis" (none), a grid name, or "several"."""
    diff = [n for n, (f, _) in PARAMETERS.items() if not np.isclose(getattr(act, f), getattr(ref, f), rtol=1e-12)]
    return "thesis" if not diff else diff[0] if len(diff) == 1 else "several"


def describe(act: Actuator) -> dict:
    """The actuator's parameters (SI), eq 5.1 and ``F x m``."""
    return {"force_n": act.force_n, "stroke_m": act.stroke_m, "moving_mass_kg": act.moving_mass_kg,
            "momentum_ns": act.momentum_ns(), "force_x_mass_n_kg": act.force_n * act.moving_mass_kg,
            "changed": changed(act)}


def sized_model(model: mujoco.MjModel, act: Actuator) -> mujoco.MjModel:
    """``model`` with ``act`` on its control VCAs, ``home`` at the new rest
    (:func:`twin.actuator.with_actuator`)."""
    return with_actuator(model, act)


def _head(run: Run, n: int) -> Run:
    """The first ``n`` samples of a :class:`twin.closed_loop.Run` (the record without the quiet tail)."""
    return replace(run, t=run.t[:n], hand_unit=run.hand_unit[:n], moving_mass=run.moving_mass[:n],
                   foup_acc=None if run.foup_acc is None else run.foup_acc[:n],
                   control_current=run.control_current[:n], disturbance_current=run.disturbance_current[:n])


class Sweep:
    """The study on one scene and disturbance: sized models and open loops cached per (stroke, mass).

    Parameters
    ----------
    model : mujoco.MjModel
        The scene with friction on (must have a FOUP).
    current_a : ndarray
        ``(n, len(axes))`` disturbance current [A] on the actuation VCAs.
    tuning : twin.design.tuning.TwinTuning, optional
        The DOBC's settings on every point (default the shipped ones, chosen for the thesis' VCA).
    """

    def __init__(self, model: mujoco.MjModel, current_a: np.ndarray, axes: str, tail_s: float = TAIL_S,
                 tuning: TwinTuning = TWIN_TUNING):
        self.tuning = tuning
        self.model, self.axes, self.n = model, axes, len(current_a)
        self.current = np.asarray(current_a, dtype=float)
        self.padded = np.vstack([self.current, np.zeros((int(round(tail_s / model.opt.timestep)), len(axes)))])
        self._models: dict = {}
        self._open: dict = {}
        self.runs: dict = {}  # the thesis actuator's open and closed loop (Run), for the contract's metrics

    def sized(self, act: Actuator) -> mujoco.MjModel:
        key = (act.force_n, act.stroke_m, act.moving_mass_kg)
        if key not in self._models:
            self._models[key] = sized_model(self.model, act)
        return self._models[key]

    def open_loop(self, act: Actuator):
        """The open loop on the hardware of ``act`` over the record and the quiet tail (the force range
        plays no part with the controller off, so it is shared by every force)."""
        key = (act.stroke_m, act.moving_mass_kg)
        if key not in self._open:
            self._open[key] = run(self.sized(act), self.padded, None, axes=self.axes)
        return self._open[key]

    def dobc_point(self, act: Actuator) -> dict:
        """The twin DOBC on ``act``: peaks, reductions, end-stop hits, saturation, the force it used, and
        the momentum the open loop's largest FOUP peak per axis takes (section 5.2)."""
        m = self.sized(act)
        ol = self.open_loop(act)
        cl = run(m, self.current, twin_dobc(m, self.axes, tuning=self.tuning), axes=self.axes)
        po, pc = peaks(ol, self.n), peaks(cl, self.n)
        red = reductions(po, pc)
        gear = float(m.actuator_gear[m.actuator(names.control(self.axes[0])).id, 0])
        mass = moved_mass_kg(m, self.axes)
        needed = {a: peak_momentum(ol.t[:self.n], ol.foup_acc[:self.n, i], mass)["momentum_ns"]
                  for i, a in enumerate(self.axes)}
        foup_worst = min(red[f"foup_acc_{a}"] for a in self.axes)
        if act == THESIS_ACTUATOR:
            self.runs = {"open_loop": _head(ol, self.n), "dobc": cl}
        return {**describe(act), "open_loop": po, "closed_loop": pc, "reductions": red,
                "foup_reduction_worst": foup_worst,
                "hand_unit_reduction_worst": min(red[f"hand_unit_{a}"] for a in self.axes),
                "end_stop_hits": int(cl.end_stop_hits), "saturation_fraction": float(cl.saturation_fraction),
                "stroke_peak_m": float(np.max(np.abs(cl.moving_mass))),
                "force_peak_n": float(np.max(np.abs(cl.control_current)) * gear),
                "needed_momentum_ns": needed, "moved_mass_kg": mass,
                "reaches_target": bool(cl.end_stop_hits == 0 and foup_worst >= TARGET_REDUCTION)}

    def bound_point(self, act: Actuator, dt_s: float = SIZING_BOUND_DT_S) -> dict:
        """The LP bound of :mod:`twin.studies.optimal_bound` per axis for ``act``: peak and the reduction it
        allows against the open loop's 10 kHz peak over the record. An actuator whose magnet already drifts
        past the stroke open loop, or an LP that does not solve, reports ``None`` and why."""
        m, ol = self.sized(act), self.open_loop(act)
        out = {**describe(act), "lp_dt_s": dt_s, "axes": {}}
        for i, a in enumerate(self.axes):
            open_peak = float(np.max(np.abs(ol.foup_acc[:self.n, i])))
            try:
                b, _ = axis_bound(m, ol, a, act, dt_s, n_record=self.n)
            except (InputError, RuntimeError) as exc:
                out["axes"][a] = {"peak": None, "reduction": None, "open_loop_peak": open_peak, "why": str(exc)}
                continue
            out["axes"][a] = {"peak": b.peak_mps2, "reduction": reduction(open_peak, b.peak_mps2),
                              "open_loop_peak": open_peak, "plan_stroke_peak_m": float(np.max(np.abs(b.stroke_m))),
                              "current_peak_a": float(np.max(np.abs(b.current_a))), "lp_solve_s": b.solve_s}
        reds = [e["reduction"] for e in out["axes"].values()]
        out["reduction_worst"] = None if any(r is None for r in reds) else float(min(reds))
        return out


def smallest(points: list[dict]) -> tuple[dict | None, dict | None]:
    """The smallest VCA that reaches the target (module docstring), and the best point otherwise.

    Returns
    -------
    chosen : dict or None
        The least-momentum point with no end-stop hit and worst FOUP reduction >= 70 %.
    best : dict or None
        The point of largest worst FOUP reduction among those with no end-stop hit (all points if every
        one hit).
    """
    ok = [p for p in points if p["reaches_target"]]
    chosen = min(ok, key=lambda p: (p["momentum_ns"], p["force_x_mass_n_kg"])) if ok else None
    clean = [p for p in points if p["end_stop_hits"] == 0] or points
    best = max(clean, key=lambda p: (p["foup_reduction_worst"], -p["momentum_ns"])) if clean else None
    return chosen, best


def momentum_argument(points: list[dict], thesis: dict) -> dict:
    """Section 5.2 on the twin: the thesis' VCA's capacity against the momentum its open loop's largest
    FOUP peak takes, and whether capacity above the need goes with reaching the target."""
    needed = max(thesis["needed_momentum_ns"].values())
    above = [p for p in points if p["momentum_ns"] >= needed]
    return {"available_ns": THESIS_ACTUATOR.momentum_ns(), "needed_ns_per_axis": thesis["needed_momentum_ns"],
            "needed_ns": needed, "moved_mass_kg": thesis["moved_mass_kg"],
            "thesis": {"available_ns": MOMENTUM_AVAILABLE_NS, "needed_ns": MOMENTUM_NEEDED_NS,
                       "source": "thesis section 5.2"},
            "points_with_capacity_above_need": len(above),
            "of_which_reach_target": sum(1 for p in above if p["reaches_target"]),
            "best_reduction_above_need": max((p["foup_reduction_worst"] for p in above), default=None),
            "best_reduction_below_need": max((p["foup_reduction_worst"] for p in points if p["momentum_ns"] < needed),
                                             default=None)}


@dataclass
class Result:
    """The sweep's points (:meth:`Sweep.dobc_point`), bounds (:meth:`Sweep.bound_point`), the smallest VCA
    reaching the target and the best point (:func:`smallest`), the momentum argument
    (:func:`momentum_argument`) and ``results.json``'s content."""

    points: list[dict]
    bounds: list[dict]
    chosen: dict | None
    best: dict | None
    momentum: dict
    results: dict


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, scene: str,
          grid: dict[str, list[float]] = DEFAULT_GRID, bound_on: str = "cuts", bound_dt_s: float = SIZING_BOUND_DT_S,
          tuning: TwinTuning = TWIN_TUNING, progress: bool = True) -> Result:
    """The twin DOBC on every actuator of ``grid`` (and the thesis' VCA), the LP bound where ``bound_on`` says.

    Parameters
    ----------
    model : mujoco.MjModel
        The scene with friction on (must have a FOUP).
    dist : twin.disturbance.Disturbance
    out : Path
        The finished points go to ``out / "results.json"`` (``"partial": true``) if the sweep is stopped.
    scene : str
        The scene as the user named it (recorded in the results).
    grid : dict
        Grid name (:data:`PARAMETERS`) -> values in the grid's unit (:func:`complete_grid`).
    bound_on : str
        Where the LP bound runs (:data:`BOUND_ON`): the cuts through the thesis' VCA, every grid point, none.
    bound_dt_s : float
        The bound's LP step [s].
    tuning : twin.design.tuning.TwinTuning
        The DOBC's settings on every point.
    progress : bool
        Progress bars on stderr.
    """
    grid = complete_grid(grid)
    if bound_on not in BOUND_ON:
        raise InputError(f"bound placement {bound_on!r} must be one of {', '.join(BOUND_ON)}")
    require_foup(model, scene)
    points_to_run = grid_actuators(grid)
    bound_at = {"cuts": cut_actuators(grid), "grid": points_to_run, "none": []}[bound_on]
    sweep = Sweep(model, dist.current_a, dist.axes, tuning=tuning)
    info = {"scene": scene, "disturbance": dist.source, "grid": grid, "bound_on": bound_on,
            "bound_lp_dt_s": bound_dt_s, "target_reduction": TARGET_REDUCTION,
            "smallest_means": "least momentum capacity sqrt(2 S m F) (eq 5.1), ties by least F x m, among points "
                              "with no end-stop hit and worst FOUP reduction over axes >= target (twin DOBC)",
            "controller": "twin DOBC (twin.design.tuning.twin_dobc) built on each sized scene: centring kp = m w^2, brake, "
                          "stroke guard, current limit and observer model follow the actuator; TwinTuning kept",
            "tuning": asdict(tuning)}
    points: list[dict] = []
    bounds: list[dict] = []
    kept = lambda: {**info, "grid_points": points, "bounds": bounds}  # noqa: E731
    with partial_on_stop(out / "results.json", "actuator sizing", kept):
        for act in progress_bar(points_to_run, desc="actuator_sizing DOBC", enabled=progress):
            points.append(sweep.dobc_point(act))
        for act in progress_bar(bound_at, desc="actuator_sizing LP bound", enabled=progress):
            bounds.append(sweep.bound_point(act, bound_dt_s))
    thesis = next(q for q in points if q["changed"] == "thesis")
    chosen, best = smallest(points)
    momentum = momentum_argument(points, thesis)
    res = results(sweep.runs, "dobc", extra={
        **info, "note_metrics": "metrics / runs: the thesis' VCA",
        "smallest_reaching_target": chosen, "best": best, "thesis_actuator": thesis,
        "thesis_actuator_bound": next((b for b in bounds if b["changed"] == "thesis"), None),
        "momentum_argument": momentum, "grid_points": points, "bounds": bounds})
    return Result(points, bounds, chosen, best, momentum, res)


def save(result: Result, out: Path) -> None:
    """``actuator_sizing.png``, with bounds ``actuator_sizing_cuts.png``, and ``results.json`` into ``out``."""
    save_figure(scatter_figure(result.points, result.bounds, result.momentum["needed_ns"]), out / "actuator_sizing.png")
    if result.bounds:
        save_figure(cuts_figure(result.points, result.bounds), out / "actuator_sizing_cuts.png")
    write_results(out / "results.json", result.results)


def print_summary(result: Result) -> None:
    """The table of points (:func:`print_table`), the momentum argument and the smallest VCA reaching the
    target (or the best point)."""
    print_table(result.points, result.bounds)
    momentum, chosen, best = result.momentum, result.chosen, result.best
    print(f"momentum (eq 5.1): thesis VCA {momentum['available_ns']:.3f} N s, the largest open-loop FOUP peak takes "
          f"{momentum['needed_ns']:.3f} N s (thesis {MOMENTUM_AVAILABLE_NS:g} vs {MOMENTUM_NEEDED_NS:g})")
    target = f"a worst FOUP peak change <= {change_text(TARGET_REDUCTION)}"
    if chosen is not None:
        print(f"smallest VCA reaching {target}: {chosen['force_n']:g} N, "
              f"{chosen['stroke_m'] * 1e3:g} mm, {chosen['moving_mass_kg']:g} kg (P = {chosen['momentum_ns']:.3f} N s, "
              f"worst FOUP change {change_text(chosen['foup_reduction_worst'], 1)})")
    else:
        print(f"no grid point reaches {target} without an end-stop hit; best "
              f"{change_text(best['foup_reduction_worst'], 1)} at {best['force_n']:g} N, "
              f"{best['stroke_m'] * 1e3:g} mm, {best['moving_mass_kg']:g} kg")


def print_table(points: list[dict], bounds: list[dict]) -> None:
    """One row per point, by momentum capacity: the twin DOBC's peak changes, end-stop hits and the bound."""
    by_key = {(b["force_n"], b["stroke_m"], b["moving_mass_kg"]): b for b in bounds}
    axes = "".join(k[-1] for k in points[0]["reductions"] if k.startswith("foup")) if points else ""
    print(f"{'F [N]':>6} {'S [mm]':>6} {'m [kg]':>6} {'P [Ns]':>6} " + " ".join(f"{'FOUP ' + a:>7}" for a in axes)
          + f" {'HU worst':>8} {'hits':>4} {'bound':>8}  (peak changes vs open loop, negative: smaller; "
          "bound: worst over axes)")
    for p in sorted(points, key=lambda p: p["momentum_ns"]):
        b = by_key.get((p["force_n"], p["stroke_m"], p["moving_mass_kg"]))
        bs = "" if b is None or b["reduction_worst"] is None else change_text(b["reduction_worst"], 1)
        fx = " ".join(f"{change_text(p['reductions'][k], 1):>7}" for k in p["reductions"] if k.startswith("foup"))
        print(f"{p['force_n']:>6.1f} {p['stroke_m'] * 1e3:>6.1f} {p['moving_mass_kg']:>6.2f} {p['momentum_ns']:>6.3f} "
              f"{fx} {change_text(p['hand_unit_reduction_worst'], 1):>8} {p['end_stop_hits']:>4d} {bs:>8}")


COLORS = {"thesis": "k", "force_n": "tab:red", "stroke_mm": "tab:blue", "moving_mass_kg": "tab:green",
          "several": "0.6"}
LABELS = {"force_n": "force changed", "stroke_mm": "stroke changed", "moving_mass_kg": "moving mass changed",
          "several": "several changed"}


def _thesis_text() -> str:
    a = THESIS_ACTUATOR
    return f"{a.force_n:g} N, {a.stroke_m * 1e3:g} mm, {a.moving_mass_kg:g} kg"


def scatter_figure(points: list[dict], bounds: list[dict], needed_ns: float | None):
    """Worst FOUP peak change vs open loop [%] against the momentum capacity (eq 5.1): the twin DOBC (filled;
    crossed: an end-stop hit) and the LP bound (hollow squares), coloured by the parameter changed from the
    thesis' VCA; the thesis' VCA starred, the -70 % target and the momentum the largest open-loop peak takes."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5))
    for key, col in COLORS.items():
        sel = [p for p in points if p["changed"] == key]
        if sel:
            ax.scatter([p["momentum_ns"] for p in sel], [change_pct(p["foup_reduction_worst"]) for p in sel], c=col,
                       s=30, label=f"twin DOBC, {LABELS[key]}" if key != "thesis" else None, zorder=3)
        hit = [p for p in sel if p["end_stop_hits"]]
        if hit:
            ax.scatter([p["momentum_ns"] for p in hit], [change_pct(p["foup_reduction_worst"]) for p in hit], c="m",
                       marker="x", s=60, zorder=4)
        bs = [b for b in bounds if b["changed"] == key and b["reduction_worst"] is not None]
        if bs:
            ax.scatter([b["momentum_ns"] for b in bs], [change_pct(b["reduction_worst"]) for b in bs],
                       facecolors="none", edgecolors=col, marker="s", s=45, zorder=3)
    th = [p for p in points if p["changed"] == "thesis"]
    if th:
        ax.scatter([th[0]["momentum_ns"]], [change_pct(th[0]["foup_reduction_worst"])], marker="*", s=220, c="gold",
                   edgecolors="k", zorder=5, label=f"thesis VCA ({_thesis_text()})")
    ax.axhline(change_pct(TARGET_REDUCTION), color="k", ls="--", lw=0.8,
               label=f"{change_text(TARGET_REDUCTION)} target")
    if needed_ns is not None:
        ax.axvline(needed_ns, color="0.4", ls=":", lw=1, label=f"momentum of the largest open-loop peak ({needed_ns:.2f} N s)")
    ax.scatter([], [], facecolors="none", edgecolors="k", marker="s", label="LP bound (any controller)")
    ax.scatter([], [], c="m", marker="x", label="end-stop hit")
    ax.set_xscale("log")
    ax.set_xlabel("momentum capacity sqrt(2 S m F) [N s] (eq 5.1)")
    ax.set_ylabel("worst FOUP peak change over axes\nvs open loop [%] (negative: smaller)")
    ax.grid(True, alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def cuts_figure(points: list[dict], bounds: list[dict]):
    """Along each cut through the thesis' VCA: the LP bound and the twin DOBC against the parameter."""
    plt = pyplot()
    fig, axs = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    units = {"force_n": ("peak force [N]", 1.0), "stroke_mm": ("half-stroke [mm]", 1e3),
             "moving_mass_kg": ("moving mass [kg]", 1.0)}
    for ax, (name, (label, scale)) in zip(axs, units.items()):
        field_name = PARAMETERS[name][0]
        for rows, key, style, what in ((bounds, "reduction_worst", "s-", "LP bound"),
                                       (points, "foup_reduction_worst", "o-", "twin DOBC")):
            sel = sorted((r for r in rows if r["changed"] in (name, "thesis") and r[key] is not None),
                         key=lambda r: r[field_name])
            if sel:
                ax.plot([r[field_name] * scale for r in sel], [change_pct(r[key]) for r in sel], style,
                        color=COLORS[name], mfc="none" if what == "LP bound" else COLORS[name], label=what)
        hit = [r for r in points if r["changed"] in (name, "thesis") and r["end_stop_hits"]]
        if hit:
            ax.scatter([r[field_name] * scale for r in hit], [change_pct(r["foup_reduction_worst"]) for r in hit],
                       c="m", marker="x", s=60, zorder=4, label="end-stop hit")
        ax.axhline(change_pct(TARGET_REDUCTION), color="k", ls="--", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axs[0].set_ylabel("worst FOUP peak change\nvs open loop [%] (negative: smaller)")
    fig.suptitle(f"cuts through the thesis' VCA ({_thesis_text()}); dashed: the {change_text(TARGET_REDUCTION)} target",
                 fontsize=9)
    fig.tight_layout()
    return fig
