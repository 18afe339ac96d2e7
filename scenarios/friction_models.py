"""Bearing friction laws (none, Coulomb, Stribeck, LuGre): which reproduces the thesis' 15 / 8 deg lag."""
from __future__ import annotations

import sys

from twin.arguments import Parser
from twin.cli import guarded
from twin.errors import InputError
from twin.io import run_dir
from twin.studies import friction_models


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--points", type=int, default=6, help="log-spaced sweep frequencies per case (default 6)")
    p.add_argument("--fmin", type=float, default=0.5, help="lowest sweep frequency [Hz] (default 0.5)")
    p.add_argument("--periods", type=int, default=4, help="lock-in periods per frequency (default 4)")
    p.add_argument("--tol-deg", type=float, default=0.5, help="calibration tolerance on the median lag [deg] (default 0.5)")
    p.add_argument("--workers", type=int, help="processes (default: 2 or the cores there are)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--out", help="output folder (default runs/friction_models-<timestamp>/)")
    args = p.parse_args(argv)
    if args.periods < 1:
        raise InputError(f"--periods = {args.periods} must be >= 1")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers = {args.workers} must be >= 1")
    if not args.tol_deg > 0:
        raise InputError(f"--tol-deg = {args.tol_deg} must be > 0")
    scenes = friction_models.STUDY_SCENES
    for s in scenes:
        friction_models.band(s, args.points, args.fmin)  # refuses a bad grid before any work
    out = run_dir(args.out, "friction_models")
    result = friction_models.study(scenes, out=out, points=args.points, fmin_hz=args.fmin, periods=args.periods,
                                   tol_deg=args.tol_deg, workers=args.workers, progress=not args.quiet)
    friction_models.save(result, out)
    friction_models.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
