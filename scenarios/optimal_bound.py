"""The physical limit: the best FOUP acceleration peak any controller of the actuator could reach (LP)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.scenes import load_model, scene_file, scene_name
from twin.studies import optimal_bound


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    harness.add_actuator_arguments(p)
    harness.add_bound_step_argument(p, optimal_bound.BOUND_DT_S)
    args = p.parse_args(argv)
    actuator = harness.controller_actuator(args)  # the study runs the shipped controllers beside the bound
    dt_s = harness.bound_step_s(args)
    name = f"optimal_bound-{scene_name(args.scene)}"
    scene = load_model(args.scene)
    optimal_bound.require_foup(scene, args.scene)
    optimal_bound.check_step(scene, dt_s)
    model, dist, out = harness.start(args, args.scene, name)
    result = optimal_bound.study(model, dist, out, scene=args.scene, actuator=actuator, dt_s=dt_s,
                                 progress=not args.quiet)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    optimal_bound.save(result, out)
    optimal_bound.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
