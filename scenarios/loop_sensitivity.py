"""The controllers' linear loops on a scene (friction off): closed/open ratios, sensitivity, Bode's integral.

In seconds: every chosen shipped controller's linear law, and that of a controller file of your own which returns
one of the shipped classes, closed around the scene's linearization with the testbed's one-sample
read delay, each axis driven alone on its actuation VCA. Per controller and axis the closed/open ratio of the
hand unit, the magnet stroke and the FOUP across the band, the loop's own sensitivity, Bode's integral against
the open loop's unstable poles, the largest closed-loop pole and the least damped mode beside the plant's.
"""
from __future__ import annotations

import sys

from twin import harness
from twin.arguments import Parser
from twin.cli import guarded
from twin.design.controller_set import Controllers, choose
from twin.design.tuning import SHIPPED
from twin.errors import InputError
from twin.io import run_dir
from twin.loop_response import controller_state_space
from twin.scenes import driven_axes, load_model, require_loop, scene_file, scene_name
from twin.studies import loop_sensitivity as ls


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", default="foup_xy", help="the scene (default foup_xy)")
    p.add_argument("--controllers", default=None,
                   help="comma-separated, of " + ", ".join(SHIPPED) + " (default: every one that fits the scene; "
                        "shaped_dobc needs the scene its filter was trained for, foup_xy, lqg a scene with a FOUP)")
    p.add_argument("--controller-file", action="append", default=[], metavar="F.py",
                   help="a controller of your own (repeat for several): a Python file defining make(model, axes) -> "
                        "controller and optionally NAME; its linear law is read if it is one of the shipped classes "
                        "(DoublePI, DOBC, ShapedDOBC, LQGController), e.g. twin_dobc with a tuning of yours "
                        "(docs/robustness_families.md, 'Your own controller'); default: none")
    p.add_argument("--fmin", type=float, default=0.5, help="lowest frequency [Hz] (default 0.5)")
    p.add_argument("--fmax", type=float, default=100.0, help="highest frequency [Hz] (default 100)")
    p.add_argument("--points", type=int, default=600, help="frequencies, geometric (default 600)")
    p.add_argument("--out", help="output folder (default runs/loop_sensitivity-<scene>-<timestamp>/)")
    args = p.parse_args(argv)
    chosen = choose(args.controllers, args.scene, args.controller_file)
    model = load_model(args.scene)
    f = ls.frequency_grid(args.fmin, args.fmax, args.points, float(model.opt.timestep))
    axes = driven_axes(model)
    require_loop(model, args.scene, axes)
    # built and checked now, as robustness_families does; a controller of your own needs a linear law here
    made = Controllers(model, axes, chosen, harness.controller_files(args.controller_file))
    controllers = {c: made.fresh(c) for c in made.names()}
    for name in made.own:
        try:
            controller_state_space(controllers[name], len(axes))
        except TypeError as exc:  # no linear law, or one built for other axes
            hint = ("; `oht-twin run robustness_families --controller-file` judges it in the time domain"
                    if "no linear law" in str(exc) else "")
            raise InputError(f"controller {name!r}: {exc}{hint}") from None
    out = run_dir(args.out, f"{ls.NAME}-{scene_name(args.scene)}")
    result = ls.study(model, scene_name(args.scene), controllers, f)
    result.results.update(scene_file(args.scene))
    ls.save(result, out)
    ls.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
