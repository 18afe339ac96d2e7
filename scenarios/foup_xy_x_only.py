"""Multi-axis system, X disturbed only, X and Y DOBCs (Figure 4-11)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import foup_xy_x_only


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, recording=True).parse_args(argv)
    model, dist, out = harness.start(args, foup_xy_x_only.SCENE, foup_xy_x_only.NAME, foup_xy_x_only.controllers_for_gains)
    if dist.current_a[:, 1:].any():
        print(f"X disturbed only (Figure 4-11): the disturbance's Y current (peak {abs(dist.current_a[:, 1]).max():.2f} "
              f"A) is not played")
    result = foup_xy_x_only.study(model, dist, out, gains=args.pi_gains, progress=not args.quiet)
    foup_xy_x_only.save(result, out, full_rate=args.full_rate_recording)
    foup_xy_x_only.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
