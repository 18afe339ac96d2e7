"""Beyond the thesis: the shaped DOBC (LP-trained cancellation filter), and a Kalman filter estimating the FOUP's
acceleration from the allowed sensors with LQG on it, against the twin DOBC and the LP bound.

Main controller: the shaped DOBC (``twin.tuning.twin_shaped_dobc``, the filter shipped for ``scene_foup_xy`` or
``--filter`` from ``oht-twin run train_shaped_dobc``). The LQG run keeps the Kalman filter's FOUP estimate
(future work 5)."""
from __future__ import annotations

import sys

from twin import experiment


def main(argv: list[str] | None = None) -> int:
    from twin import advanced
    from twin import optimal_bound as ob
    from twin.closed_loop import run
    from twin.io import save_figure, write_json
    from twin.scenes import load_model
    from twin.shaping import SHIPPED_FILTER, filter_actuator, read_filter, require_fit
    from twin.tuning import twin_dobc, twin_lqg, twin_shaped_dobc

    p = experiment.scenario_parser(__doc__, gains=False)
    p.add_argument("--no-bound", action="store_true", help="skip the optimal-bound LP (~1 min)")
    p.add_argument("--filter", help="a shaped-DOBC filter JSON (default: the one shipped for scene_foup_xy)")
    args = p.parse_args(argv)
    shaping_filter = read_filter(args.filter or SHIPPED_FILTER)
    require_fit(shaping_filter, load_model("foup_xy"), "xy", f"--filter {args.filter}",
                filter_actuator(args.filter or SHIPPED_FILTER))
    model, dist, out = experiment.start(args, "foup_xy", "foup_xy_advanced")
    cur, axes = dist.current_a, dist.axes
    lqg = twin_lqg(model, axes)
    lqg.record(len(cur))
    info = {"scene": "foup_xy", "disturbance": dist.source, "shaped_dobc_filter": str(args.filter or SHIPPED_FILTER)}
    runs = experiment.run_each({
        "open_loop": lambda: run(model, cur, None, axes=axes),
        "dobc": lambda: run(model, cur, twin_dobc(model, axes), axes=axes),
        "lqg": lambda: run(model, cur, lqg, axes=axes, accel_seed=args.seed),
        "shaped_dobc": lambda: run(model, cur, twin_shaped_dobc(model, axes, shaping_filter), axes=axes)}, out, info)
    kalman = advanced.estimate_accuracy(runs["lqg"], lqg.estimate_log)
    extra = {**info, "kalman_foup_estimate": kalman, "lqg": advanced.describe(lqg)}
    if not args.no_bound:
        extra["bound"], _ = ob.bound_section(model, cur, axes, runs)
    res = experiment.results(runs, "shaped_dobc", extra=extra)
    save_figure(advanced.figure(runs, lqg.estimate_log), out / "foup_xy_advanced.png")
    write_json(out / "results.json", res)
    advanced.print_summary(res)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
