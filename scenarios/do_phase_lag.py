"""Disturbance observer phase lag (Figure 4-6, Table 4.1): observed vs actual disturbance, eqs 4.4-4.6."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import do_phase_lag


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, gains=False).parse_args(argv)
    model, dist, out = harness.start(args, do_phase_lag.SCENE, "do_phase_lag")
    result = do_phase_lag.study(model, dist)
    do_phase_lag.save(result, out)
    do_phase_lag.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
