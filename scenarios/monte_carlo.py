"""Robustness of the twin DOBC: Monte Carlo over masses, springs, dampers (+-20 %) and disturbance seeds.

The controller is designed on the nominal scene; every draw scales the plant's body masses, joint and
tendon stiffnesses and dampings by independent uniform factors and replays the disturbance current of
one of a few references (learnt once by ILC on the nominal scene). In-process by default (draws stepped
together on ``mujoco.batch``), ``--workers N`` on a LocalCluster bound to 127.0.0.1, ``--scheduler
ADDRESS`` on a running dask cluster. Results do not depend on how the draws are split.
"""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import asdict

from sysid.plant import InputError


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="foup_xy", help="scene short name or file (default foup_xy)")
    p.add_argument("--draws", type=int, default=50, help="number of perturbed plants (default 50)")
    p.add_argument("--spread", type=float, default=0.2, help="factors uniform in [1 - s, 1 + s] (default 0.2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the parameter draws")
    p.add_argument("--seeds", default="0,5,7", help="synthetic OHT references (disturbance seeds), comma-separated")
    p.add_argument("--reference-acc", help="one acceleration reference CSV instead of the synthetic ones (ILC)")
    p.add_argument("--current", help="one disturbance current CSV instead, played as is")
    p.add_argument("--duration", type=float, help="[s] of each disturbance to play (default: all of it)")
    p.add_argument("--batch", type=int, default=16, help="draws stepped together in one mujoco.batch (default 16)")
    p.add_argument("--runner", default="batch", help="batch (mujoco.batch) or sequential (twin.closed_loop.run)")
    p.add_argument("--threads", type=int, help="threads of each batch (default: all cores in-process, 1 per "
                                               "dask worker)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="start a LocalCluster of N worker processes on 127.0.0.1")
    g.add_argument("--scheduler", help="address of a running dask scheduler (tcp://HOST:PORT)")
    p.add_argument("--connect-timeout", type=float, default=10.0, help="[s] to reach --scheduler (default 10)")
    p.add_argument("--controller", default="dobc", help="dobc (twin DOBC, default) or shaped_dobc (the shipped "
                                                        "shaped DOBC, twin.shaping)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", help="output folder (default runs/monte_carlo-<scene>-<timestamp>/)")
    return p


def main(argv: list[str] | None = None) -> int:
    from twin import experiment
    from twin import monte_carlo as mc
    from twin.io import partial_on_stop, run_dir, save_figure, write_atomic, write_json
    from twin.scenes import load_model, scene_name
    from twin.tuning import SHAPED_TUNING, TWIN_TUNING

    args = parser().parse_args(argv)
    seeds = experiment.parse_seeds(args.seeds)
    if args.current or args.reference_acc:
        seeds = [args.seed]  # one profile: its seed is only a label
    mc.check_options(args.draws, args.spread, seeds)
    mc.chunks([], args.batch)
    if args.runner not in ("batch", "sequential"):
        raise InputError(f"--runner {args.runner!r} must be batch or sequential")
    if args.threads is not None and args.threads < 1:
        raise InputError(f"--threads {args.threads} must be >= 1")
    mc.check_controller(args.controller)
    model = load_model(args.scene, friction=True)
    plans = {s: experiment.plan_disturbance(args.scene, current_csv=args.current, reference_csv=args.reference_acc,
                                            seed=s, duration_s=args.duration) for s in seeds}
    client, cluster = mc.connect(scheduler=args.scheduler, workers=args.workers, timeout_s=args.connect_timeout)
    try:
        name = f"monte_carlo-{scene_name(args.scene)}"
        out = run_dir(args.out, name)
        with partial_on_stop(out / "results.json", "learning the disturbances"):
            dists = {s: p.realize() for s, p in plans.items()}
        for s, d in dists.items():
            if d.reference_text is not None:
                write_atomic(out / f"reference_acc_seed{s}.csv", d.reference_text)
        axes = next(iter(dists.values())).axes
        threads = args.threads or ((os.cpu_count() or 1) if client is None else 1)
        study = mc.Study(str(args.scene), axes, {s: d.current_a for s, d in dists.items()}, runner=args.runner,
                         nthread=threads, spread=args.spread, controller_name=args.controller)
        els = mc.elements(model)
        draws = mc.make_draws(model, args.draws, args.seed, args.spread, seeds)
        by_index = {d.index: d for d in draws + mc.nominal_draws(model, seeds)}
        info = {"scene": scene_name(args.scene), "axes": axes, "draws": args.draws, "spread": args.spread,
                "seed": args.seed, "disturbance_seeds": seeds,
                "disturbances": {str(s): d.source for s, d in dists.items()},
                "disturbance_note": "each disturbance current is learnt once by ILC on the nominal scene and "
                                    "replayed on every perturbed plant of its seed",
                "controller": mc.CONTROLLERS[args.controller][1] + " designed on the nominal scene",
                "tuning": asdict(TWIN_TUNING if args.controller == "dobc" else SHAPED_TUNING),
                "runner": args.runner, "batch_size": args.batch,
                "threads_per_batch": threads,
                "cluster": args.scheduler or (f"LocalCluster({args.workers} workers)" if args.workers else None),
                "parameters": [{"key": e.key, "nominal": e.nominal} for e in els]}
        nominal: list[dict] = []
        rows: list[dict] = []

        def report(partial: bool, speed=None) -> dict:
            summ = mc.summary(rows, nominal, els, by_index)
            res = {**info, "metrics": mc.nominal_metrics(nominal), "summary": summ, "nominal_runs": nominal,
                   "per_draw": rows, "speed": speed, "partial": partial}
            return res

        with partial_on_stop(out / "results.json", "monte carlo", lambda: report(True)):
            done, _ = mc.run_draws(study, mc.nominal_draws(model, seeds), args.batch, client, progress=False)
            nominal[:] = sorted(done, key=lambda r: -r["index"])  # in the order of --seeds
            _, speed = mc.run_draws(study, draws, args.batch, client, progress=not args.quiet,
                                    on_chunk=lambda r: rows.__setitem__(slice(None), r))
        res = report(False, speed)
        save_figure(mc.histogram_figure(rows, nominal, f"{info['scene']}: {args.draws} draws, +-{100 * args.spread:g} %"),
                    out / "monte_carlo.png")
        write_json(out / "results.json", res)
        mc.print_table(res["summary"])
        print(f"{speed['draws_per_min']:.1f} draws/min, {speed['us_per_sim_sample']:.2f} us per simulated sample "
              f"({args.runner}); wrote {out}")
    finally:
        mc.disconnect(client, cluster)
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
