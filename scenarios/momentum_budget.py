"""Momentum budget (eq 5.1): what the control VCA can give vs what the largest open-loop FOUP peak takes."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.studies import momentum_budget


def main(argv: list[str] | None = None) -> int:
    args = harness.scenario_parser(__doc__, gains=False).parse_args(argv)
    model, dist, out = harness.start(args, momentum_budget.SCENE, momentum_budget.NAME)
    result = momentum_budget.study(model, dist)
    momentum_budget.save(result, out)
    momentum_budget.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
