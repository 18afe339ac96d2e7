"""Shaped DOBC vs twin DOBC on many references the filter was not trained on: FOUP reduction, end stops, stroke.

The filter is the one shipped for scene_foup_xy, or ``--filter``; ``--stroke-mm`` / ``--force-n`` /
``--moving-mass-kg`` judge on another control VCA (the one a ``--filter`` from ``train_shaped_dobc`` was trained
for; a filter for another actuator is refused).

References: the synthetic OHT references ``--test-seeds`` (learnt by ILC; ranges like ``10-29``) and your own
disturbance currents ``--test-current`` (repeat). The usual ``--seed`` / ``--current`` / ``--reference-acc`` is
the reference of ``runs`` and ``metrics`` in ``results.json``, and is judged too. A reference the filter file
says it was trained on is reported as trained, not counted in ``judged.summary``.
"""
from __future__ import annotations

import sys

from twin import harness
from twin.actuator import resized
from twin.cli import guarded
from twin.design.filters import SHIPPED_FILTER, filter_actuator, filter_training, read_filter, require_fit
from twin.disturbance import plan_disturbance
from twin.scenes import driven_axes, load_model, require_foup, scene_file, scene_name
from twin.studies import judge_shaped_dobc


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--filter", help="a shaped-DOBC filter JSON (default: the one shipped for scene_foup_xy)")
    p.add_argument("--test-seeds", default="10-29", help="synthetic OHT references to judge on (default "
                                                         "%(default)s; '' for none)")
    p.add_argument("--test-current", action="append", default=[], help="a disturbance current CSV to judge on "
                                                                       "(repeat; default none)")
    harness.add_actuator_arguments(p)
    args = p.parse_args(argv)
    harness.check_disturbance_options(args)
    actuator = harness.controller_actuator(args)
    path = args.filter or SHIPPED_FILTER
    shaping_filter = read_filter(path)
    trained_on = filter_training(path)
    model0 = load_model(args.scene)
    require_foup(model0, args.scene, "the shaped DOBC is trained and judged on the FOUP's acceleration")
    require_fit(shaping_filter, resized(model0, actuator), driven_axes(model0), f"--filter {path}",
                filter_actuator(path), hint="give the same --stroke-mm / --force-n / --moving-mass-kg")
    seeds = harness.parse_seeds(args.test_seeds, "--test-seeds") if args.test_seeds.strip() else []
    references = harness.seed_plans(args, args.scene, seeds)
    references.update({c: plan_disturbance(args.scene, current_csv=c, duration_s=args.duration)
                       for c in args.test_current})
    model, dist, out = harness.start(args, args.scene, f"judge_shaped_dobc-{scene_name(args.scene)}")
    synthetic = args.current is None and args.reference_acc is None
    main_name = harness.seed_name(harness.reference_kind(args), args.seed) if synthetic else dist.source
    result = judge_shaped_dobc.study(model, dist, out, shaping=shaping_filter, references=references,
                                     main_name=main_name, scene=args.scene, filter_source=str(path),
                                     trained_on=trained_on, actuator=actuator, progress=not args.quiet)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    judge_shaped_dobc.save(result, out)
    judge_shaped_dobc.print_summary(result.judgement)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
