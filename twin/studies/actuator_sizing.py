"""Actuator sizing (thesis future work 1, eq 5.1): which control VCA lets the twin reach a 70 % FOUP reduction.

A grid over peak force ``F``, half-stroke ``S`` and moving mass ``m`` of the control VCA (both axes the
same). Each point is the scene with that actuator (:func:`sized_model`: :func:`twin.optimal_bound.
with_actuator`, then the ``home`` rest settled again, since a heavier magnet also stretches the hoist
cables), driven by the scenario's disturbance current, open loop and with the twin DOBC built on it
(:func:`twin.tuning.twin_dobc` reads stroke, current limit and moving mass from the scene: the centring
``kp = m w^2``, the brake and the observer's lumped model follow the actuator; the remaining settings,
:class:`twin.tuning.TwinTuning`, were chosen for the thesis' actuator and are kept). Per point: the
reduction of every contract peak (against the open loop of the same hardware), end-stop hits, and the
momentum capacity ``P = sqrt(2 S m F)`` (eq 5.1). Along one-dimensional cuts through the thesis' actuator
(or on the whole grid) also the non-causal LP bound (:mod:`twin.optimal_bound`): the best reduction any
controller of that actuator could reach.

"The smallest VCA that reaches 70 %" (:func:`smallest`): among the points with no end-stop hit whose worst
FOUP peak reduction over the axes is >= 70 % with the twin DOBC, the one of least momentum capacity
(eq 5.1, the thesis' own measure of an inertial actuator's size), ties broken by least ``F x m``.
"""
from __future__ import annotations

import itertools

import mujoco
import numpy as np

from sysid.plant import InputError
from twin.optimal_bound import Actuator, with_actuator

#: grid names (as ``--grid NAME=V1,V2``): the Actuator field and the factor from the grid's unit to SI
PARAMETERS = {"force_n": ("force_n", 1.0), "stroke_mm": ("stroke_m", 1e-3), "moving_mass_kg": ("moving_mass_kg", 1.0)}
#: default grid: half, once and twice the thesis' VCA (33 N, 11.2 mm, 1 kg) in each parameter
DEFAULT_GRID = ["force_n=16.5,33,66", "stroke_mm=5.6,11.2,22.4", "moving_mass_kg=0.5,1,2"]
THESIS_ACTUATOR = Actuator()
TARGET_REDUCTION = 0.70
#: LP step of the sweep's bound [s]: 10 ms (modes above 40 Hz kept as their static gain); measured on seed
#: 0, X, the thesis' VCA: 0.00404 m/s^2 against 0.00424 at the 5 ms default, 6 s against 41 s per axis
SIZING_BOUND_DT_S = 0.01
#: quiet time after the record for the bound (the plan must leave the magnet able to stop) [s]
TAIL_S = 0.5


def parse_grid(items: list[str] | None) -> dict[str, list[float]]:
    """``["force_n=10,33", "stroke_mm=5"]`` -> ``{"force_n": [10.0, 33.0], "stroke_mm": [5.0]}``; a name left
    out keeps the thesis' value. Bad names, non-numbers, non-finite or non-positive values raise
    ``InputError`` (one line), before any work."""
    grid: dict[str, list[float]] = {}
    for item in items or []:
        name, sep, values = item.partition("=")
        if not sep or name not in PARAMETERS:
            raise InputError(f"--grid {item!r}: expected NAME=V1,V2,... with NAME one of {', '.join(PARAMETERS)}")
        if name in grid:
            raise InputError(f"--grid {item!r}: {name} given twice")
        try:
            vals = [float(v) for v in values.split(",")]
        except ValueError:
            raise InputError(f"--grid {item!r}: values must be numbers") from None
        bad = [v for v in vals if not (np.isfinite(v) and v > 0)]
        if bad:
            raise InputError(f"--grid {item!r}: {bad[0]!r} is not a positive finite number")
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
    (:func:`twin.optimal_bound.with_actuator`)."""
    return with_actuator(model, act)


def moved_mass_kg(model: mujoco.MjModel, axes: str) -> float:
    """What the control VCAs push against: the hand unit's subtree without the magnets (hand unit + FOUP) [kg]."""
    magnets = [model.jnt_bodyid[model.joint(f"moving_mass_{a}").id] for a in axes]
    return float(model.body_subtreemass[model.body("hand_unit").id] - sum(model.body_mass[b] for b in magnets))


def _peaks(run, n: int) -> dict:
    out = {}
    for i, a in enumerate(run.axes):
        out[f"hand_unit_{a}"] = float(np.max(np.abs(run.hand_unit[:n, i])))
        out[f"foup_acc_{a}"] = float(np.max(np.abs(run.foup_acc[:n, i])))
        out[f"moving_mass_stroke_{a}"] = float(np.max(np.abs(run.moving_mass[:n, i])))
    return out


def _head(run, n: int):
    """The first ``n`` samples of a :class:`twin.closed_loop.Run` (the record without the quiet tail)."""
    from dataclasses import replace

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
    tuning : twin.tuning.TwinTuning, optional
        The DOBC's settings on every point (default the shipped ones, chosen for the thesis' VCA).
    """

    def __init__(self, model: mujoco.MjModel, current_a: np.ndarray, axes: str, tail_s: float = TAIL_S,
                 tuning=None):
        from twin.tuning import TWIN_TUNING

        self.tuning = TWIN_TUNING if tuning is None else tuning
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
        from twin.closed_loop import run

        key = (act.stroke_m, act.moving_mass_kg)
        if key not in self._open:
            self._open[key] = run(self.sized(act), self.padded, None, axes=self.axes)
        return self._open[key]

    def dobc_point(self, act: Actuator) -> dict:
        """The twin DOBC on ``act``: peaks, reductions, end-stop hits, saturation, the force it used, and
        the momentum the open loop's largest FOUP peak per axis takes (section 5.2)."""
        from twin.closed_loop import run
        from twin.experiment import peak_momentum
        from twin.tuning import twin_dobc

        m = self.sized(act)
        ol = self.open_loop(act)
        cl = run(m, self.current, twin_dobc(m, self.axes, tuning=self.tuning), axes=self.axes)
        po, pc = _peaks(ol, self.n), _peaks(cl, self.n)
        red = {k: 1.0 - pc[k] / v for k, v in po.items() if not k.startswith("moving_mass")}
        gear = float(m.actuator_gear[m.actuator(f"control_{self.axes[0]}").id, 0])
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
        """The LP bound of :mod:`twin.optimal_bound` per axis for ``act``: peak and the reduction it allows
        against the open loop's 10 kHz peak over the record. An actuator whose magnet already drifts past
        the stroke open loop, or an LP that does not solve, reports ``None`` and why."""
        from twin.optimal_bound import axis_bound

        m, ol = self.sized(act), self.open_loop(act)
        out = {**describe(act), "lp_dt_s": dt_s, "axes": {}}
        for i, a in enumerate(self.axes):
            open_peak = float(np.max(np.abs(ol.foup_acc[:self.n, i])))
            try:
                b, _ = axis_bound(m, ol, a, act, dt_s, n_record=self.n)
            except (InputError, RuntimeError) as exc:
                out["axes"][a] = {"peak": None, "reduction": None, "open_loop_peak": open_peak, "why": str(exc)}
                continue
            out["axes"][a] = {"peak": b.peak_mps2, "reduction": 1.0 - b.peak_mps2 / open_peak,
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
            "thesis": {"available_ns": 0.86, "needed_ns": 0.924, "source": "thesis section 5.2"},
            "points_with_capacity_above_need": len(above),
            "of_which_reach_target": sum(1 for p in above if p["reaches_target"]),
            "best_reduction_above_need": max((p["foup_reduction_worst"] for p in above), default=None),
            "best_reduction_below_need": max((p["foup_reduction_worst"] for p in points if p["momentum_ns"] < needed),
                                             default=None)}


COLORS = {"thesis": "k", "force_n": "tab:red", "stroke_mm": "tab:blue", "moving_mass_kg": "tab:green",
          "several": "0.6"}
LABELS = {"force_n": "force changed", "stroke_mm": "stroke changed", "moving_mass_kg": "moving mass changed",
          "several": "several changed"}


def scatter_figure(points: list[dict], bounds: list[dict], needed_ns: float | None):
    """Worst FOUP reduction against the momentum capacity (eq 5.1): the twin DOBC (filled; crossed: an
    end-stop hit) and the LP bound (hollow squares), coloured by the parameter changed from the thesis'
    VCA; the thesis' VCA starred, the 70 % target and the momentum the largest open-loop peak takes."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(8, 5))
    for key, col in COLORS.items():
        sel = [p for p in points if p["changed"] == key]
        if sel:
            ax.scatter([p["momentum_ns"] for p in sel], [100 * p["foup_reduction_worst"] for p in sel], c=col, s=30,
                       label=f"twin DOBC, {LABELS[key]}" if key != "thesis" else None, zorder=3)
        hit = [p for p in sel if p["end_stop_hits"]]
        if hit:
            ax.scatter([p["momentum_ns"] for p in hit], [100 * p["foup_reduction_worst"] for p in hit], c="m",
                       marker="x", s=60, zorder=4)
        bs = [b for b in bounds if b["changed"] == key and b["reduction_worst"] is not None]
        if bs:
            ax.scatter([b["momentum_ns"] for b in bs], [100 * b["reduction_worst"] for b in bs], facecolors="none",
                       edgecolors=col, marker="s", s=45, zorder=3)
    th = [p for p in points if p["changed"] == "thesis"]
    if th:
        ax.scatter([th[0]["momentum_ns"]], [100 * th[0]["foup_reduction_worst"]], marker="*", s=220, c="gold",
                   edgecolors="k", zorder=5, label="thesis VCA (33 N, 11.2 mm, 1 kg)")
    ax.axhline(100 * TARGET_REDUCTION, color="k", ls="--", lw=0.8, label="70 % target")
    if needed_ns is not None:
        ax.axvline(needed_ns, color="0.4", ls=":", lw=1, label=f"momentum of the largest open-loop peak ({needed_ns:.2f} N s)")
    ax.scatter([], [], facecolors="none", edgecolors="k", marker="s", label="LP bound (any controller)")
    ax.scatter([], [], c="m", marker="x", label="end-stop hit")
    ax.set_xscale("log")
    ax.set_xlabel("momentum capacity sqrt(2 S m F) [N s] (eq 5.1)")
    ax.set_ylabel("worst FOUP peak reduction over axes [%]")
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
                ax.plot([r[field_name] * scale for r in sel], [100 * r[key] for r in sel], style,
                        color=COLORS[name], mfc="none" if what == "LP bound" else COLORS[name], label=what)
        hit = [r for r in points if r["changed"] in (name, "thesis") and r["end_stop_hits"]]
        if hit:
            ax.scatter([r[field_name] * scale for r in hit], [100 * r["foup_reduction_worst"] for r in hit], c="m",
                       marker="x", s=60, zorder=4, label="end-stop hit")
        ax.axhline(100 * TARGET_REDUCTION, color="k", ls="--", lw=0.8)
        ax.set_xlabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axs[0].set_ylabel("worst FOUP peak reduction [%]")
    fig.suptitle("cuts through the thesis' VCA (33 N, 11.2 mm, 1 kg); dashed: 70 %", fontsize=9)
    fig.tight_layout()
    return fig


def print_table(points: list[dict], bounds: list[dict]) -> None:
    by_key = {(b["force_n"], b["stroke_m"], b["moving_mass_kg"]): b for b in bounds}
    axes = "".join(k[-1] for k in points[0]["reductions"] if k.startswith("foup")) if points else ""
    print(f"{'F [N]':>6} {'S [mm]':>6} {'m [kg]':>6} {'P [Ns]':>6} " + " ".join(f"{'FOUP ' + a:>6}" for a in axes)
          + f" {'HU worst':>8} {'hits':>4} {'bound':>6}  (reductions; bound: worst over axes)")
    for p in sorted(points, key=lambda p: p["momentum_ns"]):
        b = by_key.get((p["force_n"], p["stroke_m"], p["moving_mass_kg"]))
        bs = "" if b is None or b["reduction_worst"] is None else f"{100 * b['reduction_worst']:5.1f}%"
        fx = "  ".join(f"{100 * p['reductions'][k]:5.1f}%" for k in p["reductions"] if k.startswith("foup"))
        print(f"{p['force_n']:>6.1f} {p['stroke_m'] * 1e3:>6.1f} {p['moving_mass_kg']:>6.2f} {p['momentum_ns']:>6.3f} "
              f"{fx} {100 * p['hand_unit_reduction_worst']:>7.1f}% {p['end_stop_hits']:>4d} {bs:>6}")

