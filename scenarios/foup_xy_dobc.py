"""Multi-axis DOBC, X and Y disturbed together (Figure 4-12)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import foup_xy_dobc


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, recording=True).parse_args(argv)
    model, dist, out = harness.start(args, foup_xy_dobc.SCENE, foup_xy_dobc.NAME, foup_xy_dobc.controllers_for_gains)
    result = foup_xy_dobc.study(model, dist, out, gains=args.pi_gains, progress=not args.quiet)
    foup_xy_dobc.save(result, out, full_rate=args.full_rate_recording)
    foup_xy_dobc.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
