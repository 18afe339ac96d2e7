"""Grid search of the twin DOBC's settings on tuning references (how twin/design/tuning.py was chosen), the best points
and the shipped tuning judged on held-out references."""
from __future__ import annotations

import sys

from sysid.reference import DEFAULT_KIND, KINDS
from twin import harness
from twin.arguments import Parser
from twin.cli import guarded
from twin.design.tuning import TUNING_SEEDS
from twin.disturbance import plan_disturbance
from twin.errors import InputError
from twin.io import run_dir
from twin.scenes import load_model, scene_file, scene_name
from twin.studies import tune_dobc

#: the default grid: around the shipped values (twin/design/tuning.py)
GRID = ["centring_hz=3,4,5.5", "q_rad_s=300,500", "observer_gain=0.6,0.8,1.0"]
#: the default held-out references: no tuning or shaping choice looked at them
JUDGE_SEEDS = "10-19"


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", default="foup_xy", help="scene to tune on (default foup_xy)")
    p.add_argument("--seeds", default=",".join(map(str, TUNING_SEEDS)), help="tuning references, comma-separated (default %(default)s)")
    p.add_argument("--kind", default=DEFAULT_KIND, choices=list(KINDS),
                   help="kind of the tuning and held-out references (default %(default)s, as the shipped tuning)")
    p.add_argument("--ilc-model-update", action="store_true",
                   help="learn the references on the twin's measured response after iteration 3, as `oht-twin ilc "
                        "--model-update` (default off)")
    p.add_argument("--judge-seeds", default=JUDGE_SEEDS,
                   help="held-out references the best points and the shipped tuning are judged on (ranges like "
                        "10-19; default %(default)s)")
    p.add_argument("--judge-top", type=int, default=tune_dobc.JUDGE_TOP,
                   help="best-ranked points judged on them, besides the shipped tuning (default %(default)s; 0: none)")
    p.add_argument("--grid", action="append", help=f"NAME=V1,V2 (repeat; default {' '.join(GRID)})")
    p.add_argument("--duration", type=float, help="[s] of each reference to use (default: all)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--out", help="output folder (default runs/tune_dobc-<timestamp>/)")
    args = p.parse_args(argv)
    harness.check_disturbance_options(args)
    grid = harness.parse_grid(args.grid or GRID, tune_dobc.FIELDS)
    tune_dobc.check_grid(grid, "--grid", dt=float(load_model(args.scene).opt.timestep))
    seeds = harness.parse_seeds(args.seeds)
    if args.judge_top < 0:
        raise InputError(f"--judge-top {args.judge_top} must be >= 0")
    judge_seeds = harness.parse_seeds(args.judge_seeds, "--judge-seeds")
    both = sorted(set(seeds) & set(judge_seeds))
    if both and args.judge_top:
        raise InputError(f"--judge-seeds: seed {both[0]} is in --seeds; held-out references must not be tuned on")
    judge_seeds = judge_seeds if args.judge_top else []
    model = load_model(args.scene, friction=True)

    def plan(seed):
        return plan_disturbance(args.scene, seed=seed, duration_s=args.duration, kind=args.kind,
                                model_update=args.ilc_model_update)

    plans = {s: plan(s) for s in seeds}
    judge_plans = {s: plan(s) for s in judge_seeds}
    out = run_dir(args.out, f"tune_dobc-{scene_name(args.scene)}")
    result = tune_dobc.study(model, plans, grid, out, scene=args.scene, kind=args.kind, judge_plans=judge_plans,
                             judge_top=args.judge_top, progress=not args.quiet)
    result.results.update(scene_file(args.scene))  # which file ran, for a copy
    tune_dobc.save(result, out)
    tune_dobc.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
