"""Open loop vs the twin DOBC on the single-axis FOUP system (Figure 4-9), beside the thesis' recipe (eq 4.7, ZOH)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import foup_x_dobc


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, recording=True).parse_args(argv)
    model, dist, out = harness.start(args, foup_x_dobc.SCENE, foup_x_dobc.NAME, foup_x_dobc.controllers_for_gains)
    result = foup_x_dobc.study(model, dist, out, gains=args.pi_gains, progress=not args.quiet)
    foup_x_dobc.save(result, out, full_rate=args.full_rate_recording)
    foup_x_dobc.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
