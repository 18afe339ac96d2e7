"""Disturbance observer sampled by Tustin, ZOH or pole-zero matching: conditioning, lag, closed-loop peaks (future work 7)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.scenes import scene_file
from twin.studies import discretization


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_x", help="scene of the twin closed-loop runs (default foup_x)")
    args = p.parse_args(argv)
    model, dist, out = harness.start(args, args.scene, "discretization")
    result = discretization.study(model, dist, out, scene=args.scene)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    discretization.save(result, out)
    discretization.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
