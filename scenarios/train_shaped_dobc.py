"""Train the shaped DOBC's cancellation filter by LP on the twin (the best causal filter of its family for the
FOUP peak within the stroke), then judge it against the twin DOBC on references it was not trained on.

Training references: the synthetic OHT references ``--train-seeds`` (learnt by ILC) or your own disturbance
currents ``--train-current``. The judged reference is the usual ``--seed`` / ``--current`` /
``--reference-acc`` (``runs`` and ``metrics`` of ``results.json``); ``--test-seeds`` adds more. The filter is
written to ``shaped_dobc_filter.json``; ``oht-twin run foup_xy_advanced --filter`` runs it (a filter for the
thesis' actuator), ``oht-twin run judge_shaped_dobc --filter`` judges it. ``--stroke-mm`` / ``--force-n`` /
``--moving-mass-kg`` train for another control VCA (the file records which; the disturbances are the scene's).
"""
from __future__ import annotations

import sys

import numpy as np

from controllers.shaped_dobc import CancellationFilter
from twin import harness
from twin.cli import guarded
from twin.design import shaping
from twin.disturbance import plan_disturbance
from twin.errors import InputError
from twin.scenes import load_model, require_foup, scene_file, scene_name
from twin.studies import train_shaped_dobc


def _int_list(text: str, name: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} {text!r}: expected comma-separated integers") from None
    if not values:
        raise InputError(f"{name} is empty")
    return values


def _float_list(text: str, name: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{name} {text!r}: expected comma-separated numbers") from None


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--train-seeds", default=",".join(map(str, shaping.SHAPING_SEEDS)),
                   help="synthetic OHT references to train on (default %(default)s)")
    p.add_argument("--train-current", action="extend", nargs="+", metavar="CSV",
                   help="disturbance current CSVs to train on (several after one flag, or the flag repeated; "
                        "replaces --train-seeds)")
    p.add_argument("--test-seeds", default="7", help="more synthetic references to judge on (default %(default)s; "
                                                     "'' for none)")
    p.add_argument("--iterations", type=int, default=2, help="LP reruns around the last filter (default 2)")
    p.add_argument("--stroke-share", type=float, default=shaping.STROKE_SHARE,
                   help="share of the stroke the LP may plan to use [1] (default %(default)s)")
    p.add_argument("--poles-hz", default=",".join(f"{f:g}" for f in shaping.DEFAULT_POLES_HZ),
                   help="poles of the filter's Laguerre networks [Hz] (default %(default)s)")
    p.add_argument("--sizes", default=",".join(map(str, shaping.DEFAULT_SIZES)),
                   help="states of each network (default %(default)s)")
    p.add_argument("--preview-ms", default="", help="also the LP's optimum if the disturbance estimate were known "
                                                    "this far ahead [ms], e.g. 10,25,50 (non-causal; LP only; default none)")
    harness.add_actuator_arguments(p)
    args = p.parse_args(argv)
    harness.check_disturbance_options(args)
    actuator = harness.controller_actuator(args)
    model0 = load_model(args.scene)
    require_foup(model0, args.scene, "the shaped DOBC is trained and judged on the FOUP's acceleration")
    poles, sizes = _float_list(args.poles_hz, "--poles-hz"), _int_list(args.sizes, "--sizes")
    try:
        CancellationFilter(np.zeros((1, 1 + sum(sizes))), tuple(poles), tuple(sizes), float(model0.opt.timestep))
    except ValueError as exc:
        raise InputError(f"--poles-hz / --sizes: {exc}") from None
    if args.iterations < 0 or args.iterations > 10:
        raise InputError(f"--iterations {args.iterations} must be in [0, 10]")
    if not 0 < args.stroke_share <= 1:
        raise InputError(f"--stroke-share {args.stroke_share} must be in (0, 1]")
    test_seeds = harness.parse_seeds(args.test_seeds, "--test-seeds") if args.test_seeds.strip() else []
    previews_s = (tuple(1e-3 * v for v in _float_list(args.preview_ms, "--preview-ms")) if args.preview_ms.strip()
                  else ())
    if any(not (0 < v <= shaping.MAX_PREVIEW_S) for v in previews_s):
        raise InputError(f"--preview-ms {args.preview_ms!r}: each must be in (0, {1e3 * shaping.MAX_PREVIEW_S:g}] ms")
    if args.train_current:
        training = {path: plan_disturbance(args.scene, current_csv=path, duration_s=args.duration)
                    for path in args.train_current}
    else:
        train_seeds = harness.parse_seeds(args.train_seeds, "--train-seeds")
        training = harness.seed_plans(args, args.scene, train_seeds)
    tested = harness.seed_plans(args, args.scene, test_seeds)
    model, dist, out = harness.start(args, args.scene, f"train_shaped_dobc-{scene_name(args.scene)}")
    synthetic = args.current is None and args.reference_acc is None
    main_name = harness.seed_name(harness.reference_kind(args), args.seed) if synthetic else dist.source
    result = train_shaped_dobc.study(model, dist, out, training=training, tested=tested, main_name=main_name,
                                     scene=args.scene, actuator=actuator, pole_hz=tuple(poles), sizes=tuple(sizes),
                                     iterations=args.iterations, stroke_share=args.stroke_share,
                                     previews_s=previews_s, progress=not args.quiet)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    train_shaped_dobc.save(result, out)
    train_shaped_dobc.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
