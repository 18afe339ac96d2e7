"""Every shipped controller on every family of inputs (reference kinds, played impacts, slow forcing): harm and hits.

Families: the synthetic references of each kind (``--seeds``, learnt by ILC), your own records (``--record``,
conditioned and learnt as ``oht-twin ilc`` does), played impact currents (``--impact-seeds``), and slow forcing at
the actuation VCAs' full current (a step, 0.5-3 Hz sines, a 0.5-50 Hz chirp); per family and controller the median
and worst reduction per signal, the worst harm, end-stop hits and the stroke peak, the open loop's floor (how far
its peaks move under 1 mA nudges, ``--nudges``), and a sensitivity scan of small sines over 0.5-50 Hz
(``--no-scan`` skips it).
"""
from __future__ import annotations

import sys
from pathlib import Path

from sysid.reference import KINDS
from twin import harness, learn_disturbance
from twin.arguments import Parser, check_duration
from twin.cli import guarded
from twin.design.controller_set import choose
from twin.disturbance import plan_disturbance, record_report
from twin.errors import InputError
from twin.io import partial_on_stop, run_dir
from twin.scenes import driven_axes, load_model, require_foup, scene_file, scene_name
from twin.studies import robustness_families as rf


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", default="foup_xy", help="a scene with a FOUP (default foup_xy)")
    p.add_argument("--seeds", default="0-4", help="seeds of each reference kind (default %(default)s)")
    p.add_argument("--impact-seeds", default="0-4", help="seeds of the played impact currents (default %(default)s)")
    p.add_argument("--controllers", default=None,
                   help="comma-separated, of " + ", ".join(rf.CONTROLLERS) + " (default: every one that fits the "
                        "scene; shaped_dobc needs the scene its filter was trained for, foup_xy)")
    p.add_argument("--controller-file", action="append", default=[],
                   help="a Python file of your own controller, judged beside the shipped ones: it defines "
                        "make(model, axes) -> controller with reset(batch) and step(x_hu, x_mm) -> current (repeat "
                        "for several; default: none)")
    p.add_argument("--record", action="append", default=[], metavar="CSV",
                   help="a measured hand-unit acceleration (time_s,acc_x_mps2[,acc_y_mps2]), conditioned and learnt by "
                        "ILC as `oht-twin ilc` does, judged as one more family, records (repeat for several; default: "
                        "none)")
    p.add_argument("--duration", type=float, default=3.0, help="[s] of each impact and slow-forcing input (default 3)")
    p.add_argument("--no-scan", action="store_true", help="skip the sensitivity scan")
    p.add_argument("--nudges", type=int, default=rf.NUDGES,
                   help="nudged open loops per input for the open loop's floor (default %(default)s; 0 skips it)")
    p.add_argument("--ilc-model-update", action="store_true",
                   help="learn the references on the twin's measured response after iteration 3, as `oht-twin ilc "
                        "--model-update` (default off)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", help="output folder (default runs/robustness_families-<scene>-<timestamp>/)")
    args = p.parse_args(argv)
    seeds = harness.parse_seeds(args.seeds, "--seeds")
    impact_seeds = harness.parse_seeds(args.impact_seeds, "--impact-seeds")
    chosen = choose(args.controllers, args.scene, args.controller_file)
    if args.nudges < 0:
        raise InputError(f"--nudges {args.nudges} must be >= 0")
    check_duration(args.duration, 1.0)
    model = load_model(args.scene, friction=True)
    require_foup(model, args.scene, "the families are judged on the FOUP's acceleration")
    own = harness.controller_files(args.controller_file)
    axes = driven_axes(model)
    controllers = rf.Controllers(model, axes, chosen, own)  # designed now: one that is not a controller is refused
    plans = {kind: {f"seed {s}": plan_disturbance(args.scene, seed=s, kind=kind, model_update=args.ilc_model_update)
                    for s in seeds} for kind in KINDS}
    if args.record:  # each file checked now (columns, rate, units), before any work
        plans[rf.RECORDS] = {name: plan_disturbance(args.scene, reference_csv=path, model_update=args.ilc_model_update)
                             for name, path in record_names(args.record).items()}
    out = run_dir(args.out, f"{rf.NAME}-{scene_name(args.scene)}")
    checks = {}  # a record's replay check, as `oht-twin ilc` reports it
    inputs = {}
    with partial_on_stop(out / "results.json", "learning the references"):
        for family, per in plans.items():
            inputs[family] = {}
            for name, plan in per.items():
                dist = plan.realize(progress=not args.quiet)
                inputs[family][name] = rf.on_axes(dist.current_a, dist.axes, axes)
                if (report := record_report(dist)) is not None:
                    checks[name] = report
    dt = float(model.opt.timestep)
    inputs["impacts"] = {f"seed {s}": rf.impact_currents(s, dt, axes, args.duration) for s in impact_seeds}
    inputs["slow"] = rf.slow_forcing(model, axes, args.duration)
    with partial_on_stop(out / "results.json", rf.NAME):
        result = rf.study(model, scene_name(args.scene), inputs, controllers, out=out, scan=not args.no_scan,
                          nudges=args.nudges, progress=not args.quiet)
    if checks:
        result.results["record_checks"] = checks
    result.results.update(scene_file(args.scene))
    rf.save(result, out)
    rf.print_summary(result)
    for name, check in checks.items():
        print(f"record {name}: the open-loop replay on the twin: {learn_disturbance.replay_line(check)}")
        # where the record's motion sits says which controllers can help on it, and which may harm
        if (where := learn_disturbance.authority_text(check.get("record_displacement_band_shares"))) is not None:
            print(f"  {where}")
        for warning in check["warnings"]:
            print(f"  {warning}")
    print(f"wrote {out}")
    return 0


def record_names(paths: list[str]) -> dict[str, Path]:
    """Each record's name in the results (its file name without the suffix; two files of one name get ``-2``,
    ``-3``); the same file twice is refused (it would count one record twice in the family's median and worst)."""
    out: dict[str, Path] = {}
    for p in map(Path, paths):
        if any(p.resolve() == q.resolve() for q in out.values()):
            raise InputError(f"--record {p}: given twice (each record counts once in the family's median and worst)")
        name, k = p.stem, 1
        while name in out:
            k += 1
            name = f"{p.stem}-{k}"
        out[name] = p
    return out


if __name__ == "__main__":
    sys.exit(guarded(main))
