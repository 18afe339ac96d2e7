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

from sysid.plant import InputError
from twin import experiment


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
    from twin import shaping
    from twin.closed_loop import run
    from twin.io import partial_on_stop, save_figure, write_json
    from twin import optimal_bound as ob
    from twin.scenes import load_model, scene_name
    from twin.tuning import SHAPED_TUNING, scene_actuator, twin_dobc, twin_shaped_dobc

    p = experiment.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--train-seeds", default=",".join(map(str, shaping.SHAPING_SEEDS)),
                   help="synthetic OHT references to train on (default %(default)s)")
    p.add_argument("--train-current", action="append", help="a disturbance current CSV to train on (repeat; "
                                                            "replaces --train-seeds)")
    p.add_argument("--test-seeds", default="7", help="more synthetic references to judge on (default %(default)s; "
                                                     "'' for none)")
    p.add_argument("--iterations", type=int, default=2, help="LP reruns around the last filter (default 2)")
    p.add_argument("--stroke-share", type=float, default=shaping.STROKE_SHARE,
                   help="share of the stroke the LP may plan to use (default %(default)s)")
    p.add_argument("--poles-hz", default=",".join(f"{f:g}" for f in shaping.DEFAULT_POLES_HZ),
                   help="poles of the filter's Laguerre networks [Hz] (default %(default)s)")
    p.add_argument("--sizes", default=",".join(map(str, shaping.DEFAULT_SIZES)),
                   help="states of each network (default %(default)s)")
    p.add_argument("--preview-ms", default="", help="also the LP's optimum if the disturbance estimate were known "
                                                    "this far ahead, e.g. 10,25,50 (non-causal; LP only)")
    ob.add_actuator_arguments(p, bound=False)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    actuator = shaping.controller_actuator(args)
    model0 = load_model(args.scene)
    ob.require_foup(model0, args.scene)
    poles, sizes = _float_list(args.poles_hz, "--poles-hz"), _int_list(args.sizes, "--sizes")
    try:
        from controllers.shaped_dobc import CancellationFilter

        CancellationFilter(np.zeros((1, 1 + sum(sizes))), tuple(poles), tuple(sizes), float(model0.opt.timestep))
    except ValueError as exc:
        raise InputError(f"--poles-hz / --sizes: {exc}") from None
    if args.iterations < 0 or args.iterations > 10:
        raise InputError(f"--iterations {args.iterations} must be in [0, 10]")
    if not 0 < args.stroke_share <= 1:
        raise InputError(f"--stroke-share {args.stroke_share} must be in (0, 1]")
    test_seeds = experiment.parse_seeds(args.test_seeds, "--test-seeds") if args.test_seeds.strip() else []
    previews_s = tuple(1e-3 * v for v in _float_list(args.preview_ms, "--preview-ms")) if args.preview_ms.strip() else ()
    if any(not (0 < v <= 0.5) for v in previews_s):
        raise InputError(f"--preview-ms {args.preview_ms!r}: each must be in (0, 500] ms")
    if args.train_current:
        plans = {path: experiment.plan_disturbance(args.scene, current_csv=path, duration_s=args.duration)
                 for path in args.train_current}
    else:
        train_seeds = experiment.parse_seeds(args.train_seeds, "--train-seeds")
        plans = {f"seed {s}": experiment.plan_disturbance(args.scene, seed=s, duration_s=args.duration)
                 for s in train_seeds}
    judged = {f"seed {s}": experiment.plan_disturbance(args.scene, seed=s, duration_s=args.duration)
              for s in test_seeds}
    model, dist, out = experiment.start(args, args.scene, f"train_shaped_dobc-{scene_name(args.scene)}")
    model = ob.resized(model, actuator)
    axes = dist.axes
    trained_for = scene_actuator(model, axes[0])
    info = {"scene": args.scene, "disturbance": dist.source, "actuator": trained_for, "training": list(plans),
            "tested": list(judged),
            "stroke_share": args.stroke_share, "tuning": {"centring_hz": SHAPED_TUNING.centring_hz,
                                                          "q_rad_s": SHAPED_TUNING.q_rad_s}}
    with partial_on_stop(out / "results.json", "training the shaped DOBC", lambda: info):
        train_dist = {name: plan.realize(progress=not args.quiet).current_a for name, plan in plans.items()}
        trained = shaping.train(model, train_dist, axes=axes, pole_hz=poles, sizes=sizes, iterations=args.iterations,
                                stroke_share=args.stroke_share, progress=not args.quiet)
    shaping.write_filter(out / "shaped_dobc_filter.json", trained.shaping,
                         {"scene": args.scene, "training": list(plans), "stroke_share": args.stroke_share,
                          "actuator": trained_for})
    runs = experiment.run_each({
        "open_loop": lambda: run(model, dist.current_a, None, axes=axes),
        "dobc": lambda: run(model, dist.current_a, twin_dobc(model, axes), axes=axes),
        "shaped_dobc": lambda: run(model, dist.current_a, twin_shaped_dobc(model, axes, trained.shaping),
                                   axes=axes)}, out, info)
    main_name = f"seed {args.seed}" if args.current is None and args.reference_acc is None else dist.source
    judged_runs = {main_name: dist.current_a,
                   **{name: plan.realize(progress=not args.quiet).current_a for name, plan in judged.items()}}
    judgement = shaping.judge(model, {**train_dist, **judged_runs}, trained.shaping, axes, trained_on=list(plans),
                              open_peaks=trained.open_peaks)
    extra = {**info, **trained.report(), "judged": judgement}
    if previews_s:
        extra["preview_study"] = shaping.preview_study(model, train_dist, trained.shaping, axes=axes,
                                                       previews_s=previews_s, stroke_share=args.stroke_share,
                                                       progress=not args.quiet, open_peaks=trained.open_peaks)
    res = experiment.results(runs, "shaped_dobc", extra=extra)
    save_figure(shaping.figure(trained.shaping, runs), out / "train_shaped_dobc.png")
    write_json(out / "results.json", res)
    shaping.print_judgement(judgement, res)
    for ms, v in res.get("preview_study", {}).get("lp_worst_reduction_by_preview_ms", {}).items():
        print(f"LP optimum with the estimate known {ms} ms ahead: {100 * v:.1f} %"
              + (" (causal: the filter's own family)" if float(ms) == 0 else " (non-causal)"))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
