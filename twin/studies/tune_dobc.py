"""Grid search of :class:`twin.design.tuning.TwinTuning` on a scene: how the twin's DOBC settings were chosen.

Each grid point is a ``TwinTuning`` (the named fields replaced), run as the twin DOBC on the ILC current of
every tuning reference; its score is the worst reduction over the contract's signals and references, and
a point with an end-stop hit has no score (``None``: the thesis' first design rule is never to hit the base).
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


def check_grid(grid: dict[str, list[float]], source: str = "tuning grid") -> None:
    """Refuse (``InputError``, the message starting with ``source``) a grid naming a field that is not one of
    :data:`FIELDS` or with a point that is not a valid ``TwinTuning`` (every point is built)."""
    unknown = [name for name in grid if name not in FIELDS]
    if unknown:
        raise InputError(f"{source}: {unknown[0]!r} is not one of {', '.join(FIELDS)}")
    for point in points(grid):
        try:
            replace(TWIN_TUNING, **point)
        except ValueError as exc:
            raise InputError(f"{source}: {exc}") from None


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
          scene: str, progress: bool = True) -> Result:
    """Rank ``grid`` on ``model`` (bearing friction on) over the tuning references ``plans`` (seed -> planned
    disturbance, learnt here by ILC where needed). After each point the ranking so far goes to
    ``out / "results.json"`` (``partial``). ``scene`` is recorded in the results."""
    check_grid(grid)
    if not plans:
        raise InputError("tuning needs at least one reference")
    seeds = list(plans)
    info = {"scene": scene, "seeds": seeds, "grid": grid}
    cases = []
    for seed, plan in plans.items():
        dist = plan.realize(progress=progress)
        cases.append(Case(seed, dist.current_a, peaks(run(model, dist.current_a, None, axes=dist.axes))))
    axes = next(iter(plans.values())).axes

    def partial(rows):
        write_results(out / "results.json", {**info, "ranked": ranked(rows), "partial": True})

    rows = search(model, axes, cases, grid, progress=progress, on_row=partial)
    return Result(rows, {**info, "best": rows[0], "ranked": rows, "partial": False})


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
    save_figure(figure(s.ranked), out / "tune_dobc.png")


def print_summary(s: Result) -> None:
    """The ten best points and the best one's score, as the worst peak change (negative: smaller)."""
    print(f"{'worst change':>12}  point")
    for r in s.ranked[:10]:
        print(f"{'hit' if r['score'] is None else change_text(r['score'], 1):>12}  {r['point']}")
    best = s.ranked[0]
    print(f"best: {best['point']} (worst peak change vs open loop "
          + ("- : every point hit an end stop" if best["score"] is None else change_text(best["score"], 1))
          + f" over {len(s.results['seeds'])} references)")


def figure(rows: list[dict]):
    """The ranked points' scores as bars of the worst peak change [%] (red: an end-stop hit)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(10, 0.3 * len(rows) + 1.5))
    labels = [", ".join(f"{k}={v:g}" for k, v in r["point"].items()) or "shipped" for r in rows]
    worst = [0.0 if r["score"] is None else change_pct(r["score"]) for r in rows]
    colors = ["tab:red" if r["score"] is None else "tab:green" for r in rows]
    ax.barh(range(len(rows)), worst, color=colors)
    ax.set_yticks(range(len(rows)), labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("worst peak change vs open loop over signals and tuning references [%]\n"
                  "(negative: smaller; red: an end-stop hit)")
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    return fig
