"""Grid search of :class:`twin.design.tuning.TwinTuning` on a scene: how the twin's DOBC settings were chosen.

Each grid point is a ``TwinTuning`` (the named fields replaced), run as the twin DOBC on the ILC current of
every tuning reference; its score is the worst reduction over the contract's signals and references, and
a point with an end-stop hit has no score (``None``: the thesis' first design rule is never to hit the base).
The best-ranked points and the shipped tuning are then judged on held-out references (:func:`judge`): three
tuning references rank a grid, they do not say how a point does on references it was not chosen on.
"""
from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import mujoco
import numpy as np

from sysid.progress import progress_bar
from twin.closed_loop import run
from twin.design.tuning import TWIN_TUNING, TwinTuning, twin_dobc
from twin.disturbance import DisturbancePlan
from twin.errors import InputError
from twin.io import pyplot, save_figure, write_results
from twin.metrics import change_pct, change_text, peaks, reductions

#: the fields of :class:`twin.design.tuning.TwinTuning` a grid may vary
FIELDS = tuple(sorted(f.name for f in fields(TwinTuning)))
#: best-ranked points judged on the held-out references (the shipped tuning is judged too)
JUDGE_TOP = 3


def check_grid(grid: dict[str, list[float]], source: str = "tuning grid", dt: float | None = None) -> None:
    """Refuse (``InputError``, the message starting with ``source``) a grid naming a field that is not one of
    :data:`FIELDS` or with a point that is not a valid ``TwinTuning`` (every point is built); with the loop's step
    ``dt`` [s], also a centring or a Q corner at or past the loop's Nyquist frequency."""
    unknown = [name for name in grid if name not in FIELDS]
    if unknown:
        raise InputError(f"{source}: {unknown[0]!r} is not one of {', '.join(FIELDS)}")
    for point in points(grid):
        try:
            replace(TWIN_TUNING, **point)
        except ValueError as exc:
            raise InputError(f"{source}: {exc}") from None
    if dt is None:
        return
    for name, nyquist, unit in (("centring_hz", 0.5 / dt, "Hz"), ("q_rad_s", np.pi / dt, "rad/s")):
        past = [v for v in grid.get(name, []) if not v < nyquist]
        if past:
            raise InputError(f"{source}: {name}={past[0]:g} is at or past the loop's Nyquist frequency ({nyquist:.4g} "
                             f"{unit} at its {dt:g} s step)")


def is_shipped(tuning: dict) -> bool:
    """Whether ``tuning`` (a grid row's ``asdict`` of a ``TwinTuning``) is the shipped :data:`TWIN_TUNING`, field by
    field to round-off (a grid's value written out in decimal need not be the shipped float's bits)."""
    shipped = asdict(TWIN_TUNING)
    return set(tuning) == set(shipped) and all(
        np.allclose(tuning[k], shipped[k], rtol=1e-12, atol=0.0) for k in shipped)


def points(grid: dict[str, list[float]]) -> list[dict[str, float]]:
    """Every combination of the grid's values, the first name varying slowest."""
    names = list(grid)
    return [dict(zip(names, combo)) for combo in itertools.product(*(grid[n] for n in names))]


@dataclass
class Case:
    """One tuning reference: its disturbance current and open-loop peaks."""

    seed: int
    current_a: np.ndarray
    open_loop: dict


@dataclass
class Result:
    """The grid points ranked best first (:func:`search`) and ``results.json``'s content."""

    ranked: list[dict]
    results: dict


def study(model: mujoco.MjModel, plans: dict[int, DisturbancePlan], grid: dict[str, list[float]], out: Path, *,
          scene: str, kind: str = "joint-rings", judge_plans: dict[int, DisturbancePlan] | None = None,
          judge_top: int = JUDGE_TOP, progress: bool = True) -> Result:
    """Rank ``grid`` on ``model`` (bearing friction on) over the tuning references ``plans`` (seed -> planned
    disturbance, learnt here by ILC where needed), then judge the ``judge_top`` best-ranked scored points and the
    shipped tuning on the held-out references ``judge_plans`` (none: no judging). After each point the ranking so
    far goes to ``out / "results.json"`` (``partial``). ``scene`` and the references' ``kind`` are recorded in the
    results."""
    check_grid(grid)
    if not plans:
        raise InputError("tuning needs at least one reference")
    judge_plans = judge_plans or {}
    both = sorted(set(plans) & set(judge_plans))
    if both:
        raise InputError(f"judge seed {both[0]} is a tuning seed: held-out references must not be tuned on")
    if judge_top < 0:
        raise InputError(f"judge top {judge_top} must be >= 0 points")
    info = {"scene": scene, "kind": kind, "seeds": list(plans), "grid": grid,
            "duration_s": next(iter(plans.values())).duration_s}  # None: each reference whole
    cases = _cases(model, plans, progress)
    axes = next(iter(plans.values())).axes

    def partial(rows):
        write_results(out / "results.json", {**info, "ranked": ranked(rows), "partial": True})

    rows = search(model, axes, cases, grid, progress=progress, on_row=partial)
    results = {**info, "best": rows[0], "ranked": rows, "partial": False}
    if judge_plans and judge_top:
        results["judged"] = judge(model, axes, _cases(model, judge_plans, progress), rows, judge_top,
                                  progress=progress)
    return Result(rows, results)


def _cases(model, plans: dict[int, DisturbancePlan], progress: bool) -> list[Case]:
    """Each planned reference's disturbance current (learnt where needed) and its open-loop peaks."""
    cases = []
    for seed, plan in plans.items():
        dist = plan.realize(progress=progress)
        cases.append(Case(seed, dist.current_a, peaks(run(model, dist.current_a, None, axes=dist.axes))))
    return cases


def judge(model, axes: str, cases: list[Case], rows: list[dict], top: int, progress: bool = True) -> dict:
    """The ``top`` best-ranked scored points of ``rows`` (:func:`search`) and the shipped tuning (whether in the grid
    or not) on the held-out ``cases``: per point its tuning rank and score, and over the held-out references the
    median and worst of each reference's worst reduction over the contract's signals, end-stop hits and stroke peak;
    ``held_out_rank`` orders the judged points by that median (hit-free first)."""
    picked = [(i + 1, r) for i, r in enumerate(rows) if r["score"] is not None][:top]
    if not any(is_shipped(r["tuning"]) for _, r in picked):
        rank = next((i + 1 for i, r in enumerate(rows) if is_shipped(r["tuning"])), None)
        picked.append((rank, rows[rank - 1] if rank else {"point": {}, "tuning": asdict(TWIN_TUNING), "score": None}))
    points_out = []
    for rank, row in progress_bar(picked, desc="tune_dobc held-out", enabled=progress):
        runs = evaluate(model, axes, cases, TwinTuning(**row["tuning"]))
        worst = np.array([min(r["reductions"].values()) for r in runs])
        k = int(np.argmin(worst))
        points_out.append({"point": row["point"], "shipped": is_shipped(row["tuning"]), "tuning_rank": rank,
                           "tuning_score": row["score"], "median": float(np.median(worst)),
                           "worst": float(worst[k]), "worst_seed": runs[k]["seed"],
                           "end_stop_hits": int(sum(r["end_stop_hits"] for r in runs)),
                           "stroke_peak_m": float(max(r["stroke_peak_m"] for r in runs)), "runs": runs})
    order = sorted(range(len(points_out)), key=lambda i: (points_out[i]["end_stop_hits"] > 0,
                                                           -points_out[i]["median"]))
    for place, i in enumerate(order, 1):
        points_out[i]["held_out_rank"] = place
    return {"seeds": [c.seed for c in cases], "points": points_out}


def score(rows: list[dict]) -> float | None:
    """Worst reduction over signals and references; None if any run hit an end stop."""
    if any(r["end_stop_hits"] for r in rows):
        return None
    return float(min(min(r["reductions"].values()) for r in rows))


def ranked(rows: list[dict]) -> list[dict]:
    """Best score first, unscored (end-stop hits) last."""
    return sorted(rows, key=lambda row: np.inf if row["score"] is None else -row["score"])


def evaluate(model, axes: str, cases: list[Case], tuning: TwinTuning) -> list[dict]:
    """The twin DOBC with ``tuning`` on every case: reductions per signal, end-stop hits, stroke peak."""
    rows = []
    for case in cases:
        r = run(model, case.current_a, twin_dobc(model, axes, tuning=tuning), axes=axes)
        rows.append({"seed": case.seed, "reductions": reductions(case.open_loop, peaks(r)),
                     "end_stop_hits": r.end_stop_hits, "stroke_peak_m": float(np.max(np.abs(r.moving_mass)))})
    return rows


def search(model, axes: str, cases: list[Case], grid: dict[str, list[float]], progress: bool = True,
           on_row=None) -> list[dict]:
    """Every grid point evaluated (``on_row(row)`` after each, for partial results); best first."""
    out = []
    for point in progress_bar(points(grid), desc="tune_dobc", enabled=progress):
        rows = evaluate(model, axes, cases, replace(TWIN_TUNING, **point))
        out.append({"point": point, "tuning": asdict(replace(TWIN_TUNING, **point)), "score": score(rows),
                    "runs": rows})
        if on_row is not None:
            on_row(out)
    return ranked(out)


def save(s: Result, out: Path) -> None:
    """``results.json`` and ``tune_dobc.png`` into ``out``."""
    write_results(out / "results.json", s.results)
    save_figure(figure(s.ranked, s.results.get("judged"),
                       title=f"tune_dobc on {s.results['scene']}: {len(s.results['seeds'])} {s.results['kind']} tuning "
                             f"reference{'s' * (len(s.results['seeds']) != 1)}"
                             + ("" if s.results.get("duration_s") is None else
                                f", the first {s.results['duration_s']:g} s of each")), out / "tune_dobc.png")


def print_summary(s: Result) -> None:
    """The ten best points and the best one's score, as the worst peak change (negative: smaller)."""
    print(f"{'worst change':>12}  point")
    for r in s.ranked[:10]:
        print(f"{'hit' if r['score'] is None else change_text(r['score'], 1):>12}  {r['point']}")
    best = s.ranked[0]
    print(f"best: {best['point']} (worst peak change vs open loop "
          + ("- : every point hit an end stop" if best["score"] is None else change_text(best["score"], 1))
          + f" over {len(s.results['seeds'])} {s.results['kind']} reference{'s' * (len(s.results['seeds']) != 1)})")
    judged = s.results.get("judged")
    if judged:
        print(f"held out ({len(judged['seeds'])} {s.results['kind']} reference{'s' * (len(judged['seeds']) != 1)} "
              f"never tuned on; per reference its "
              f"worst signal):")
        print("place (tuning rank), worst over the tuning references, median and worst over the held-out ones:")
        print(f"{'place':>9} {'tuning':>8} {'median':>8} {'worst':>8} {'hits':>5}  point")
        for p in sorted(judged["points"], key=lambda p: p["held_out_rank"]):
            # not in the grid: no tuning score; in it without one: an end-stop hit on the tuning references
            tuning = "-" if p["tuning_rank"] is None else "hit" if p["tuning_score"] is None else \
                change_text(p["tuning_score"], 1)
            rank = f"{p['held_out_rank']} ({p['tuning_rank'] or '-'})"
            print(f"{rank:>9} {tuning:>8} {change_text(p['median'], 1):>8} {change_text(p['worst'], 1):>8} "
                  f"{p['end_stop_hits']:>5}  {_label(p)}")


def _label(p: dict) -> str:
    """A grid point as ``name=value, ...``, marked where it is the shipped tuning (``p["shipped"]``)."""
    text = ", ".join(f"{k}={v:g}" for k, v in p["point"].items())
    if not text:
        return "shipped" if p["shipped"] else "TWIN_TUNING"
    return text + (" (shipped)" if p["shipped"] else "")


def figure(rows: list[dict], judged: dict | None = None, title: str | None = None):
    """The ranked points' scores as bars of the worst peak change [%] (red: an end-stop hit); the judged points'
    held-out median (dot) and worst (cross) beside their bars."""
    plt = pyplot()
    n_rows = len(rows) + sum(p["tuning_rank"] is None for p in (judged or {}).get("points", []))
    fig, ax = plt.subplots(figsize=(10, 0.3 * n_rows + 1.8), layout="constrained")
    judged_points = (judged or {}).get("points", [])
    # a shipped tuning outside the grid has no bar: a row of its own below the grid's, markers only
    extra = [p for p in judged_points if p["tuning_rank"] is None]
    labels = [_label({"point": r["point"], "shipped": is_shipped(r["tuning"])}) for r in rows]
    labels += ["shipped (not in the grid)" for _ in extra]
    worst = [0.0 if r["score"] is None else change_pct(r["score"]) for r in rows]
    colors = ["tab:red" if r["score"] is None else "tab:green" for r in rows]
    ax.barh(range(len(rows)), worst, color=colors, label="tuning references: worst")
    for i, p in enumerate(judged_points):
        y = p["tuning_rank"] - 1 if p["tuning_rank"] is not None else len(rows) + extra.index(p)
        ax.plot(change_pct(p["median"]), y, "o", color="k", ms=5, label="held out: median" if i == 0 else None)
        ax.plot(change_pct(p["worst"]), y, "x", color="k", ms=6, label="held out: worst" if i == 0 else None)
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.invert_yaxis()
    n_judged = len((judged or {}).get("seeds", []))
    ax.set_xlabel("worst peak change vs open loop over signals [%] (negative: smaller; red: an end-stop hit)"
                  + (f"\nbars: over the tuning references; markers: median and worst over {n_judged} held-out "
                     "references" if judged else "\nover the tuning references"))
    ax.grid(True, axis="x", alpha=0.3)
    if judged:  # above the axes: over the bars it would hide the shortest
        ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, fontsize=7, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig
