"""Actuator sizing (future work 1, eq 5.1): force x stroke x moving mass grid, twin DOBC and LP bound vs 70 %.

Every grid point (and the thesis' 33 N / 11.2 mm / 1 kg VCA) runs the twin DOBC on the scene with that
actuator; the LP bound (any controller, non-causal) runs along the one-dimensional cuts through the thesis'
VCA (``--bound cuts``, default), on every point (``--bound grid``) or not at all (``--bound none``).
"""
from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np

from twin import harness
from twin.cli import guarded
from twin.design.tuning import TWIN_TUNING
from twin.errors import InputError
from twin.scenes import load_model, scene_file, scene_name
from twin.studies import actuator_sizing, optimal_bound

#: the study's default grid as ``--grid`` items
DEFAULT_GRID = [f"{name}={','.join(f'{v:g}' for v in values)}" for name, values in actuator_sizing.DEFAULT_GRID.items()]


def parse_grid(items: list[str]) -> dict[str, list[float]]:
    """``["force_n=10,33", "stroke_mm=5"]`` -> ``{"force_n": [10.0, 33.0], "stroke_mm": [5.0], "moving_mass_kg":
    [1.0]}`` (:func:`twin.studies.actuator_sizing.complete_grid`); bad names, non-numbers, non-finite or
    non-positive values raise ``InputError`` naming the ``--grid`` item."""
    grid = harness.parse_grid(items, actuator_sizing.PARAMETERS)
    for item in items:
        bad = [v for v in grid[item.partition("=")[0]] if not (np.isfinite(v) and v > 0)]
        if bad:
            raise InputError(f"--grid {item!r}: {bad[0]!r} is not a positive finite number")
    for stroke_mm in grid.get("stroke_mm", []):  # the twin DOBC runs on every point
        harness.check_controller_stroke(stroke_mm * 1e-3, f"--grid stroke_mm={stroke_mm:g}")
    return actuator_sizing.complete_grid(grid)


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--grid", action="append",
                   help=f"NAME=V1,V2 with NAME force_n, stroke_mm or moving_mass_kg (repeat; a name left out keeps "
                        f"the thesis' value; default {' '.join(DEFAULT_GRID)})")
    p.add_argument("--bound", default="cuts", help="where the LP bound runs: cuts (default), grid or none")
    harness.add_bound_step_argument(p, actuator_sizing.SIZING_BOUND_DT_S)
    p.add_argument("--observer-gain", type=float, default=TWIN_TUNING.observer_gain,
                   help=f"the DOBC observer's free gain on every point [1] (default {TWIN_TUNING.observer_gain:g}, "
                        "chosen for the thesis' stroke; 1 = the exact inverse)")
    args = p.parse_args(argv)
    grid = parse_grid(args.grid or DEFAULT_GRID)
    if args.bound not in actuator_sizing.BOUND_ON:
        raise InputError(f"--bound {args.bound!r} must be cuts, grid or none")
    dt_s = harness.bound_step_s(args)
    try:
        tuning = replace(TWIN_TUNING, observer_gain=args.observer_gain)
    except ValueError as exc:
        raise InputError(f"--observer-gain: {exc}") from None
    optimal_bound.require_foup(load_model(args.scene), args.scene)
    model, dist, out = harness.start(args, args.scene, f"actuator_sizing-{scene_name(args.scene)}")
    result = actuator_sizing.study(model, dist, out, scene=args.scene, grid=grid, bound_on=args.bound,
                                   bound_dt_s=dt_s, tuning=tuning, progress=not args.quiet)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    actuator_sizing.save(result, out)
    actuator_sizing.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
