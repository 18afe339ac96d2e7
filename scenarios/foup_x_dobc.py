"""Open loop vs DOBC on the single-axis FOUP system (Figure 4-9; observer by eq 4.7's recipe, ZOH)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import foup_x_dobc as study


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__).parse_args(argv)
    model, dist, out = harness.start(args, study.SCENE, "foup_x_dobc", study.controllers_for_gains)
    result = study.study(model, dist, out, gains=args.pi_gains)
    study.save(result, out)
    study.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
