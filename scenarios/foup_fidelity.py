"""The twin's FOUP beside the thesis' measurements (Figures 4-9, 4-11, 4-12, eq 5.1): open-loop ratios, pulse width, DOBC reductions.

For each thesis figure and every reference kind on ``--seeds`` (learnt by ILC), the open-loop FOUP
acceleration peak per hand-unit displacement peak, the FOUP pulse's width and the shipped twin DOBC's
hand-unit and FOUP reductions, beside the thesis' numbers; into ``results.json`` and ``foup_fidelity.png``.
"""
from __future__ import annotations

import sys

from controllers.constants import FOUP_FIGURES
from sysid.reference import KINDS
from twin import harness
from twin.arguments import Parser
from twin.cli import guarded
from twin.disturbance import plan_disturbance
from twin.errors import InputError
from twin.io import partial_on_stop, run_dir
from twin.scenes import load_model
from twin.studies import foup_fidelity as ff


def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="oht-twin run foup_fidelity", description=__doc__)
    p.add_argument("--seeds", default="0-4", help="seeds of each reference kind (default %(default)s)")
    p.add_argument("--kinds", default=",".join(KINDS),
                   help="comma-separated reference kinds, of " + ", ".join(KINDS) + " (default all)")
    p.add_argument("--ilc-model-update", action="store_true",
                   help="learn the references on the twin's measured response after iteration 3, as `oht-twin ilc "
                        "--model-update` (default off)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", help="output folder (default runs/foup_fidelity-<timestamp>/)")
    args = p.parse_args(argv)
    seeds = harness.parse_seeds(args.seeds, "--seeds")
    kinds = [k.strip() for k in args.kinds.split(",")]  # an empty name (a stray comma) is refused, as --seeds does
    if not kinds or any(k not in KINDS for k in kinds):
        raise InputError(f"--kinds {args.kinds!r}: each must be one of {', '.join(KINDS)}")
    scenes = sorted({spec["scene"] for spec in FOUP_FIGURES.values()})
    plans = {sc: {k: {f"seed {s}": plan_disturbance(sc, seed=s, kind=k, model_update=args.ilc_model_update)
                      for s in seeds} for k in kinds} for sc in scenes}
    out = run_dir(args.out, ff.NAME)
    with partial_on_stop(out / "results.json", "learning the references"):
        inputs = {sc: {k: {label: plan.realize(progress=not args.quiet).current_a for label, plan in per.items()}
                       for k, per in per_kind.items()} for sc, per_kind in plans.items()}
    models = {sc: load_model(sc, friction=True) for sc in scenes}
    with partial_on_stop(out / "results.json", ff.NAME):
        result = ff.study(models, inputs, out=out, progress=not args.quiet)
    ff.save(result, out)
    ff.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
