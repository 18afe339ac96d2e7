"""Double PI vs open loop on the hand unit (Figure 4-3: step, 3/8/20 Hz sines; Figure 4-4: the profile)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import pid_simulation


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, recording=True).parse_args(argv)
    model, dist, out = harness.start(args, pid_simulation.SCENE, pid_simulation.NAME,
                                     pid_simulation.controllers_for_gains)
    result = pid_simulation.study(model, dist, gains=args.pi_gains)
    pid_simulation.save(result, out, full_rate=args.full_rate_recording)
    pid_simulation.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
