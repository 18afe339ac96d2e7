"""The synthetic reference kinds side by side: acceleration spectra and where the displacement power sits."""
from __future__ import annotations

import sys

import numpy as np

from twin import harness
from twin.arguments import Parser
from twin.cli import guarded
from twin.errors import InputError
from twin.io import run_dir
from twin.studies import reference_kinds


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--seeds", default="0-9", help="seeds of each kind (default %(default)s; ranges like 10-29)")
    p.add_argument("--axes", default="xy", choices=("x", "xy"), help="axes of the references (default xy)")
    p.add_argument("--duration", type=float, default=4.0, help="length of each reference [s] (default 4)")
    p.add_argument("--out", help="output folder (default runs/reference_kinds-<timestamp>/)")
    args = p.parse_args(argv)
    seeds = harness.parse_seeds(args.seeds, "--seeds")
    if not (np.isfinite(args.duration) and args.duration >= 1.5):
        raise InputError(f"--duration {args.duration} s must be >= 1.5")
    out = run_dir(args.out, reference_kinds.NAME)
    result = reference_kinds.study(seeds, axes=args.axes, duration_s=args.duration)
    reference_kinds.save(result, out)
    reference_kinds.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
