"""Multi-axis system, X disturbed only, X and Y DOBCs (Figure 4-11)."""
from __future__ import annotations

import sys

from twin.experiment import dobc_scenario

#: the thesis' open-loop -> closed-loop peaks (section 4.3)
THESIS = {"hand_unit_x": "445 -> 275 um", "foup_acc_x": "4.70 -> 4.09 m/s^2"}


def main(argv: list[str] | None = None) -> int:
    return dobc_scenario(argv, doc=__doc__, scene="foup_xy", name="foup_xy_x_only", thesis=THESIS, x_only=True)


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
