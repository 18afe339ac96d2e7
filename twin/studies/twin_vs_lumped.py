"""The multibody twin against the lumped linear model in time (:func:`twin.compare.time_domain_comparison`):
one force profile at small and large amplitude, bearing friction off and on.

The small amplitude (100 um of hand unit in the lumped model) is the sweeps' regime; the large one (6 mm)
brings in what the lumped model leaves out (cable geometry, the coil and magnet near their strokes), once
more with the bearings' Coulomb friction.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from twin import compare
from twin.io import save_figure, write_json
from twin.scenes import scene_name

NAME = "twin_vs_lumped"


@dataclass
class Result:
    """The comparison's time series and its per-case figures (force peak [N], peaks [m], NRMSE)."""

    name: str
    seed: int
    comparison: dict
    summary: dict


def study(scene, *, duration_s: float = 6.0, seed: int = 0) -> Result:
    """Twin and lumped model under the same seeded force profile of ``duration_s`` [s] on ``scene``."""
    td = compare.time_domain_comparison(scene, duration_s=duration_s, seed=seed)
    return Result(scene_name(scene), seed, td, compare.time_domain_summary(td))


def save(s: Result, out: Path) -> None:
    """``time_domain.png`` and ``results.json`` into ``out``."""
    save_figure(compare.time_figure(s.comparison, f"{s.name}: twin vs lumped model"), out / "time_domain.png")
    write_json(out / "results.json", {"scene": s.name, "seed": s.seed, "cases": s.summary, "partial": False})


def print_summary(s: Result) -> None:
    """Per case: force peak [N], twin and lumped hand-unit peaks [um], NRMSE of the twin against the lumped."""
    print(f"{'case':<26} {'force peak [N]':>14} {'twin peak [um]':>15} {'lumped peak [um]':>17} {'NRMSE':>7}")
    for k, c in s.summary.items():
        print(f"{k:<26} {c['force_peak_n']:>14.1f} {c['twin_peak_m'] * 1e6:>15.1f} {c['lumped_peak_m'] * 1e6:>17.1f}"
              f" {c['nrmse']:>7.3f}")
