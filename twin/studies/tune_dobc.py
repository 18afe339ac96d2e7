"""Grid search of :class:`twin.tuning.TwinTuning` on a scene: how the twin's DOBC settings were chosen.

Each grid point is a ``TwinTuning`` (the named fields replaced), run as the twin DOBC on the ILC current of
every tuning reference; its score is the worst reduction over the contract's signals and references, and
a point with an end-stop hit has no score (``None``: the thesis' first design rule is never to hit the base).
"""
from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from sysid.plant import InputError
from twin.tuning import TWIN_TUNING, TwinTuning

_FIELDS = {f.name for f in fields(TwinTuning)}


def parse_grid(items: list[str] | None) -> dict[str, list[float]]:
    """``["centring_hz=3,4", "q_rad_s=300"]`` -> ``{"centring_hz": [3.0, 4.0], "q_rad_s": [300.0]}``; bad
    names or values raise ``InputError`` (checked by building every point)."""
    grid: dict[str, list[float]] = {}
    for item in items or []:
        name, sep, values = item.partition("=")
        if not sep or name not in _FIELDS:
            raise InputError(f"--grid {item!r}: expected NAME=V1,V2,... with NAME one of {', '.join(sorted(_FIELDS))}")
        try:
            grid[name] = [float(v) for v in values.split(",")]
        except ValueError:
            raise InputError(f"--grid {item!r}: values must be numbers") from None
    for point in points(grid):
        try:
            replace(TWIN_TUNING, **point)
        except ValueError as exc:
            raise InputError(f"--grid: {exc}") from None
    return grid


def points(grid: dict[str, list[float]]) -> list[dict[str, float]]:
    names = list(grid)
    return [dict(zip(names, combo)) for combo in itertools.product(*(grid[n] for n in names))]


@dataclass
class Case:
    """One tuning reference: its disturbance current and open-loop peaks."""

    seed: int
    current_a: np.ndarray
    open_loop: dict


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
    from twin.closed_loop import run
    from twin.experiment import peaks
    from twin.tuning import twin_dobc

    rows = []
    for case in cases:
        r = run(model, case.current_a, twin_dobc(model, axes, tuning=tuning), axes=axes)
        p = peaks(r)
        red = {k: 1.0 - p[k] / v for k, v in case.open_loop.items() if not k.startswith("moving_mass")}
        rows.append({"seed": case.seed, "reductions": red, "end_stop_hits": r.end_stop_hits,
                     "stroke_peak_m": float(np.max(np.abs(r.moving_mass)))})
    return rows


def search(model, axes: str, cases: list[Case], grid: dict[str, list[float]], progress: bool = True,
           on_row=None) -> list[dict]:
    """Every grid point evaluated (``on_row(row)`` after each, for partial results); best first."""
    from tqdm import tqdm

    out = []
    for point in tqdm(points(grid), desc="tune_dobc", disable=not progress):
        rows = evaluate(model, axes, cases, replace(TWIN_TUNING, **point))
        out.append({"point": point, "tuning": asdict(replace(TWIN_TUNING, **point)), "score": score(rows),
                    "runs": rows})
        if on_row is not None:
            on_row(out)
    return ranked(out)
