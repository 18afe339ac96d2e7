"""Double PI vs DOBC on the testbed-hand unit (Figures 4-4 and 4-7, Table 4.2, the 30 % threshold)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import testbed_pid_vs_dobc


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, recording=True).parse_args(argv)
    model, dist, out = harness.start(args, testbed_pid_vs_dobc.SCENE, testbed_pid_vs_dobc.NAME,
                                     testbed_pid_vs_dobc.controllers_for_gains)
    result = testbed_pid_vs_dobc.study(model, dist, out, gains=args.pi_gains, progress=not args.quiet)
    testbed_pid_vs_dobc.save(result, out, full_rate=args.full_rate_recording)
    testbed_pid_vs_dobc.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
