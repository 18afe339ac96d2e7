"""The multibody twin against the lumped linear model in time (:func:`twin.compare.time_domain_comparison`):
one force profile at small and large amplitude, bearing friction off and on.

The small amplitude (100 um of hand unit in the lumped model) is the sweeps' regime; the large one (6 mm)
brings in what the lumped model leaves out (cable geometry, the coil and magnet near their strokes), once
more with the bearings' Coulomb friction. On a scene with a FOUP, the amplitude sweep
(:func:`twin.compare.amplitude_sweep`) says at which hand-unit amplitude the FOUP starts to bump into its clamp
ends, where the lumped model (unlimited clamp stroke) stops describing the FOUP.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from twin import compare
from twin.io import save_figure, write_results
from twin.scenes import has_foup, load_model, scene_file, scene_name

NAME = "twin_vs_lumped"


@dataclass
class Result:
    """The comparison's time series and its per-case figures (force peak [N], peaks [m], NRMSE)."""

    name: str
    seed: int
    comparison: dict
    summary: dict
    amplitude: dict | None = None
    file: dict = field(default_factory=dict)  # {"scene_file": path} for a scene given by its file


def study(scene, *, duration_s: float = 6.0, seed: int = 0, progress: bool = True) -> Result:
    """Twin and lumped model under the same seeded force profile of ``duration_s`` [s] on ``scene`` (progress
    lines per case and amplitude with ``progress``)."""
    td = compare.time_domain_comparison(scene, duration_s=duration_s, seed=seed, progress=progress)
    amp = compare.amplitude_sweep(scene, seed=seed, progress=progress) if has_foup(load_model(scene)) else None
    return Result(scene_name(scene), seed, td, compare.time_domain_summary(td), amp, scene_file(scene))


def save(s: Result, out: Path) -> None:
    """``time_domain.png``, ``amplitude.png`` (with a FOUP) and ``results.json`` into ``out``."""
    save_figure(compare.time_figure(s.comparison, f"{s.name}: twin vs lumped model"), out / "time_domain.png")
    if s.amplitude is not None:
        save_figure(compare.amplitude_figure(s.amplitude, f"{s.name}: FOUP peak per hand-unit peak"),
                    out / "amplitude.png")
    write_results(out / "results.json", {"scene": s.name, **s.file, "seed": s.seed, "cases": s.summary,
                                      "amplitude_sweep": s.amplitude, "partial": False})


def print_summary(s: Result) -> None:
    """Per case: force peak [N], twin and lumped hand-unit peaks [um], NRMSE of the twin against the lumped."""
    print(f"{'case':<26} {'force peak [N]':>14} {'twin peak [um]':>15} {'lumped peak [um]':>17} {'NRMSE':>7}")
    for k, c in s.summary.items():
        print(f"{k:<26} {c['force_peak_n']:>14.1f} {c['twin_peak_m'] * 1e6:>15.1f} {c['lumped_peak_m'] * 1e6:>17.1f}"
              f" {c['nrmse']:>7.3f}")
    a = s.amplitude
    if a is not None and a["onset_hand_unit_m"] is not None:
        print(f"FOUP peak per hand-unit peak: lumped {a['lumped_ratio_per_s2']:.0f} 1/s^2, twin "
              f"{a['twin']['ratio_per_s2'][0]:.0f} 1/s^2 up to {a['linear_up_to_hand_unit_m'] * 1e6:.0f} um of hand "
              f"unit; at {a['onset_hand_unit_m'] * 1e6:.0f} um the FOUP meets its clamp ends and the lumped model no "
              f"longer holds")
    elif a is not None:
        print("FOUP peak per hand-unit peak: the twin stays linear over the whole amplitude sweep")
