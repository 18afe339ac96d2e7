"""Open loop vs DOBC on the single-axis FOUP system (Figure 4-9; observer by eq 4.7's recipe, ZOH)."""
from __future__ import annotations

import sys

from twin.experiment import dobc_scenario

#: the thesis' open-loop -> closed-loop peaks (section 4.3)
THESIS = {"hand_unit_x": "773.75 -> 352.5 um", "foup_acc_x": "2.55 -> 2.15 m/s^2"}


def main(argv: list[str] | None = None) -> int:
    return dobc_scenario(argv, doc=__doc__, scene="foup_x", name="foup_x_dobc", thesis=THESIS, x_only=False)


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
