"""Robustness of the twin DOBC: Monte Carlo over masses, springs, dampers (+-20 %) and disturbance seeds.

The controller is designed on the nominal scene; every draw scales the plant's body masses, joint and
tendon stiffnesses and dampings by independent uniform factors and replays the disturbance current of
one of a few references (learnt once by ILC on the nominal scene). In-process by default (a chunk's draws
side by side on threads), ``--workers N`` on a LocalCluster bound to 127.0.0.1, ``--scheduler
ADDRESS`` on a running dask cluster. Results do not depend on how the draws are split.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from sysid.reference import DEFAULT_KIND, KINDS
from twin import harness
from twin.arguments import Parser, seed_value
from twin.cli import guarded
from twin.design.controller_set import SCENE_OF
from twin.disturbance import plan_disturbance
from twin.errors import InputError
from twin.io import run_dir
from twin.scenes import load_model, scene_file, scene_name
from twin.studies import monte_carlo as mc


def parser() -> argparse.ArgumentParser:
    p = Parser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="foup_xy", help="scene short name or file (default foup_xy)")
    p.add_argument("--draws", type=int, default=50, help="number of perturbed plants (default 50)")
    p.add_argument("--spread", type=float, default=0.2, help="factors uniform in [1 - s, 1 + s] (default 0.2)")
    p.add_argument("--seed", type=seed_value, default=0, help="seed of the parameter draws (default 0)")
    p.add_argument("--seeds", default="0,5,7", help="synthetic OHT references (disturbance seeds), comma-separated (default 0,5,7)")
    p.add_argument("--kind", choices=list(KINDS), help=f"kind of the synthetic references (default {DEFAULT_KIND})")
    p.add_argument("--ilc-model-update", action="store_true",
                   help="learn the references on the twin's measured response after iteration 3, as `oht-twin ilc "
                        "--model-update` (default off)")
    p.add_argument("--reference-acc", help="one acceleration reference CSV instead of the synthetic ones (ILC)")
    p.add_argument("--current", help="one disturbance current CSV instead, played as is")
    p.add_argument("--duration", type=float, help="[s] of each disturbance to play (default: all of it)")
    p.add_argument("--batch", type=int, default=16, help="draws per chunk, run side by side on the chunk's threads (default 16)")
    p.add_argument("--runner", default="batch", help="batch (a chunk's draws on threads; the default) or sequential (one draw after the other)")
    p.add_argument("--threads", type=int, help="threads of each batch (default: all cores in-process, 1 per "
                                               "dask worker)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="start a LocalCluster of N worker processes on 127.0.0.1")
    g.add_argument("--scheduler", help="address of a running dask scheduler (tcp://HOST:PORT)")
    p.add_argument("--connect-timeout", type=float, default=10.0, help="[s] to reach --scheduler (default 10)")
    p.add_argument("--controller", default="dobc", help="one of " + "; ".join(
        f"{name}: {c.what}" for name, c in mc.CONTROLLERS.items()) + " (default dobc)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", help="output folder (default runs/monte_carlo-<scene>-<timestamp>/)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    harness.check_disturbance_options(args)
    seeds = harness.parse_seeds(args.seeds)
    if args.current or args.reference_acc:
        seeds = [args.seed]  # one profile: its seed is only a label
    if not (isinstance(args.draws, int) and args.draws >= 1):
        raise InputError(f"--draws {args.draws!r} must be an integer >= 1")
    if not (np.isfinite(args.spread) and 0.0 < args.spread < 1.0):
        raise InputError(f"--spread {args.spread!r} must be in (0, 1) (a factor of 1 +- spread must stay > 0)")
    if args.batch < 1:
        raise InputError(f"--batch {args.batch!r} must be >= 1")
    if args.runner not in ("batch", "sequential"):
        raise InputError(f"--runner {args.runner!r} must be batch or sequential")
    if args.threads is not None and args.threads < 1:
        raise InputError(f"--threads {args.threads} must be >= 1")
    if args.controller not in mc.CONTROLLERS:
        raise InputError(f"--controller {args.controller!r} must be {' or '.join(mc.CONTROLLERS)}")
    made_for = SCENE_OF.get(args.controller, scene_name(args.scene))
    if made_for != scene_name(args.scene):  # the shaped DOBC's filter was trained for one scene
        raise InputError(f"--controller {args.controller}: its shipped filter is for {made_for}; use dobc or "
                         f"gentle_dobc on {scene_name(args.scene)}")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers!r} must be an integer >= 1")
    if not (np.isfinite(args.connect_timeout) and args.connect_timeout > 0):
        raise InputError(f"--connect-timeout {args.connect_timeout:g} s must be a number of seconds > 0")
    if args.scheduler is not None or args.workers is not None:
        mc.require_cluster()
    model = load_model(args.scene, friction=True)
    plans = {s: plan_disturbance(args.scene, current_csv=args.current, reference_csv=args.reference_acc, seed=s,
                                 duration_s=args.duration, kind=harness.reference_kind(args),
                                 model_update=args.ilc_model_update)
             for s in seeds}
    try:
        client, cluster = mc.connect(scheduler=args.scheduler, workers=args.workers, timeout_s=args.connect_timeout)
    except mc.SchedulerUnreachable as exc:
        raise InputError(f"--scheduler {exc.address!r}: cannot reach a dask scheduler ({exc.reason})") from None
    label = args.scheduler or (f"LocalCluster({args.workers} workers)" if args.workers else None)
    try:
        out = run_dir(args.out, f"monte_carlo-{scene_name(args.scene)}")
        result = mc.study(model, plans, out, scene=args.scene, n_draws=args.draws, spread=args.spread,
                          seed=args.seed, batch_size=args.batch, runner=args.runner, threads=args.threads,
                          controller=args.controller, client=client, cluster_label=label, progress=not args.quiet)
        result.results.update(scene_file(args.scene))  # which file ran, for a copy
        mc.save(result, out)
        mc.print_summary(result)
        print(f"{mc.speed_text(result)}; wrote {out}")
    finally:
        mc.disconnect(client, cluster)
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
