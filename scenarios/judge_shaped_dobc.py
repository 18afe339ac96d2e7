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

from twin import experiment


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from twin import shaping
    from twin.closed_loop import run
    from twin.io import partial_on_stop, save_figure, write_json
    from twin.learn_disturbance import driven_axes
    from twin import optimal_bound as ob
    from twin.scenes import load_model, scene_name
    from twin.tuning import scene_actuator, twin_dobc, twin_shaped_dobc

    p = experiment.scenario_parser(__doc__, gains=False)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--filter", help="a shaped-DOBC filter JSON (default: the one shipped for scene_foup_xy)")
    p.add_argument("--test-seeds", default="10-29", help="synthetic OHT references to judge on (default "
                                                         "%(default)s; '' for none)")
    p.add_argument("--test-current", action="append", default=[], help="a disturbance current CSV to judge on "
                                                                       "(repeat)")
    ob.add_actuator_arguments(p, bound=False)
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    actuator = shaping.controller_actuator(args)
    path = args.filter or shaping.SHIPPED_FILTER
    shaping_filter = shaping.read_filter(path)
    trained_on = shaping.filter_training(path)
    model0 = load_model(args.scene)
    ob.require_foup(model0, args.scene)
    shaping.require_fit(shaping_filter, ob.resized(model0, actuator), driven_axes(model0), f"--filter {path}",
                        shaping.filter_actuator(path))
    seeds = experiment.parse_seeds(args.test_seeds, "--test-seeds") if args.test_seeds.strip() else []
    plans = {f"seed {s}": experiment.plan_disturbance(args.scene, seed=s, duration_s=args.duration) for s in seeds}
    plans.update({c: experiment.plan_disturbance(args.scene, current_csv=c, duration_s=args.duration)
                  for c in args.test_current})
    model, dist, out = experiment.start(args, args.scene, f"judge_shaped_dobc-{scene_name(args.scene)}")
    model = ob.resized(model, actuator)
    axes = dist.axes
    info = {"scene": args.scene, "disturbance": dist.source, "actuator": scene_actuator(model, axes[0]),
            "shaped_dobc_filter": str(path), "filter_trained_on": trained_on}
    runs = experiment.run_each({
        "open_loop": lambda: run(model, dist.current_a, None, axes=axes),
        "dobc": lambda: run(model, dist.current_a, twin_dobc(model, axes), axes=axes),
        "shaped_dobc": lambda: run(model, dist.current_a, twin_shaped_dobc(model, axes, shaping_filter),
                                   axes=axes)}, out, info)
    main_name = f"seed {args.seed}" if args.current is None and args.reference_acc is None else dist.source
    with partial_on_stop(out / "results.json", "learning the references", lambda: info):
        currents = {main_name: dist.current_a}
        for name, plan in tqdm(plans.items(), desc="references (ILC)", unit="reference", disable=args.quiet):
            currents[name] = plan.realize().current_a
    judgement = shaping.judge(model, currents, shaping_filter, axes, trained_on=trained_on,
                              progress=not args.quiet)
    res = experiment.results(runs, "shaped_dobc", extra={**info, "judged": judgement})
    save_figure(shaping.judgement_figure(judgement, info["actuator"]), out / "judge_shaped_dobc.png")
    write_json(out / "results.json", res)
    shaping.print_summary(judgement)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
