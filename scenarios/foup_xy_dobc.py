"""Multi-axis DOBC, X and Y disturbed together (Figure 4-12)."""
from __future__ import annotations

import sys

from twin.experiment import dobc_scenario

#: the thesis' open-loop -> closed-loop peaks (section 4.3)
THESIS = {"hand_unit_x": "816.25 -> 506.25 um (-38 %)", "foup_acc_x": "6.11 -> 3.53 m/s^2 (-42 %)", "hand_unit_y": "736.25 -> 538.75 um (-27 %)", "foup_acc_y": "3.85 -> 2.59 m/s^2 (-33 %)"}


def main(argv: list[str] | None = None) -> int:
    return dobc_scenario(argv, doc=__doc__, scene="foup_xy", name="foup_xy_dobc", thesis=THESIS, x_only=False)


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
