"""``oht-twin`` command line. Exit 0 on success, 2 on bad input with a one-line message."""
from __future__ import annotations

import argparse
import ast
import importlib.metadata
import importlib.util
import ipaddress
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

from controllers.constants import (
    LOOP_DT_S,
    OBSERVER_Q_FOUP_RAD_S,
    OBSERVER_Q_HAND_UNIT_RAD_S,
    SWEEP_AMPLITUDE_M,
    SWEEP_GRID_FOUP_HZ,
    SWEEP_GRID_HAND_UNIT_HZ,
)
from controllers.lumped_model import transfer_function_311
from controllers.observer import METHODS, discretize, observer_tf
from controllers.thesis_models import THESIS_TFS
from sysid.conditioning import HIGHPASS_HZ, TAPER_S
from sysid.conditioning import describe as describe_conditioning
from sysid.csvio import current_csv_text, read_frf_csv, reference_csv_text
from sysid.reference import DEFAULT_KIND, HAND_UNIT_PEAK_M, KINDS, oht_reference
from twin import calibrate, compare, disturbance_cache, identify, observer_bode
from twin import learn_disturbance as ld
from twin.arguments import Parser, seed_value
from twin.errors import DivergenceError, InputError, OutputError, SceneError
from twin.io import partial_on_stop, run_dir, save_figure, write_atomic, write_results
from twin.parameters import lumped_parameters
from twin.scenes import (
    MODELS_DIR,
    SCENES,
    has_foup,
    home_qpos,
    load_model,
    resolve_scene,
    scene_file,
    scene_name,
)

SCENARIOS_DIR = Path(__file__).resolve().parent.parent / "scenarios"


def scenarios() -> dict[str, str]:
    """Scenario name -> the first paragraph of its module docstring (one line), from ``scenarios/*.py``."""
    out = {}
    for path in sorted(SCENARIOS_DIR.glob("*.py")):
        if path.name.startswith("_"):
            continue
        doc = (ast.get_docstring(ast.parse(path.read_text())) or "").strip()
        out[path.stem] = " ".join(doc.split("\n\n")[0].split()) if doc else ""
    return out


def cmd_list(args) -> int:
    items = scenarios()
    width = max((len(k) for k in items), default=0)
    for name, desc in items.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def cmd_compare(args) -> int:
    model = load_model(args.scene)  # bad scene, bad response file: refused before any folder is made
    frf = None if args.frf is None else read_frf_csv(args.frf)
    if frf is None:
        compare.thesis_eq(args.scene)
    home_qpos(model)
    name = scene_name(args.scene)
    try:  # a response the twin cannot be read at is refused before any folder is made
        fc = compare.frequency_comparison(args.scene, frf)
    except InputError as exc:
        if frf is None:
            raise
        raise InputError(f"{args.frf}: {exc} (is f_hz in Hz, not rad/s?)") from None
    out = run_dir(args.out, f"compare-{name}", "compare.json")
    report = {"scene": name, **scene_file(args.scene), **({} if frf is None else {"frf_file": str(args.frf)}),
              **compare.frequency_report(fc)}
    td = compare.time_domain_comparison(args.scene, seed=args.seed, progress=not args.quiet)
    report["time_domain"] = compare.time_domain_summary(td)
    against = f"thesis eq {fc.eq}" if frf is None else "measured response"
    save_figure(compare.bode_figure(fc, f"{name}: {against}, lumped model, twin"), out / "bode.png")
    save_figure(compare.time_figure(td, f"{name}: twin vs lumped model, same force"), out / "time_domain.png")
    amp = None
    if has_foup(model):
        amp = compare.amplitude_sweep(args.scene, seed=args.seed, progress=not args.quiet)
        report["amplitude_sweep"] = amp
        save_figure(compare.amplitude_figure(amp, f"{name}: FOUP peak per hand-unit peak, same force scaled"),
                    out / "amplitude.png")
    write_results(out / "compare.json", report)
    c = report["curves"]
    if frf is None:
        print(f"{name}: thesis eq {fc.eq}; twin RMS {c['twin']['rms_db_vs_thesis']:.2f} dB, "
              f"lumped RMS {c['lumped']['rms_db_vs_thesis']:.2f} dB vs thesis; twin vs lumped "
              f"{c['twin']['rms_db_vs_lumped']:.2f} dB")
    else:
        def hz(curve, key):
            return ", ".join(f"{v:.2f}" for v in c[curve][key]) or "none"

        print(f"{name}: measured response {args.frf} ({report['points']} points, {fc.f_hz[0]:g}-{fc.f_hz[-1]:g} Hz); "
              f"twin RMS {c['twin']['rms_db_vs_measured']:.2f} dB after one gain of "
              f"{report['twin_over_measured_db']:+.2f} dB (the twin over the response), lumped RMS "
              f"{c['lumped']['rms_db_vs_measured']:.2f} dB; twin vs lumped {c['twin']['rms_db_vs_lumped']:.2f} dB")
        print(f"  resonances measured {hz('measured', 'resonances_hz')}, twin {hz('twin', 'resonances_hz')} Hz; "
              f"anti-resonances measured {hz('measured', 'antiresonances_hz')}, twin "
              f"{hz('twin', 'antiresonances_hz')} Hz")
    for k, v in report["time_domain"].items():
        print(f"  time domain {k}: NRMSE twin vs lumped {v['nrmse']:.3f}")
    if amp is not None:
        onset = amp["onset_hand_unit_m"]
        print(f"  amplitude sweep: FOUP/hand-unit peak ratio lumped {amp['lumped_ratio_per_s2']:.0f} 1/s^2, twin "
              f"{amp['twin']['ratio_per_s2'][0]:.0f} -> {amp['twin']['ratio_per_s2'][-1]:.0f} 1/s^2 from "
              f"{amp['twin']['hand_unit_peak_m'][0] * 1e6:.0f} to {amp['twin']['hand_unit_peak_m'][-1] * 1e6:.0f} um; "
              + ("the linear model holds over the whole sweep" if onset is None else
                 f"the linear model holds up to {amp['linear_up_to_hand_unit_m'] * 1e6:.0f} um of hand unit and no "
                 f"longer at {onset * 1e6:.0f} um (the FOUP meets its clamp ends)"))
    print(f"  wrote {out}")
    return 0


def cmd_sweep(args) -> int:
    setup = identify.prepare_sweep(args.scene, axis=args.axis, grid=(args.fmin, args.fmax, args.df),
                                   friction=args.friction,
                                   timestep=args.timestep, target_amplitude_m=args.amplitude_um * 1e-6)
    name = scene_name(args.scene)
    out = run_dir(args.out, f"sweep-{name}-{args.axis}", "fit.json")
    with partial_on_stop(out / "fit.json", "sweep"):
        ident = identify.identify(setup, seed=args.seed, progress=not args.quiet)
    report = {"scene": name, **scene_file(args.scene), "axis": args.axis, **identify.fit_report(ident)}
    write_atomic(out / "frf.csv", identify.frf_csv(ident["sweep"]))
    save_figure(identify.bode_figure(ident, f"{name} {args.axis}: lock-in sweep and fit"), out / "bode.png")
    save_figure(identify.validation_figure(ident["validation"], f"{name} {args.axis}"), out / "validation.png")
    write_results(out / "fit.json", report)
    sw = report["sweep"]
    feats = report["features"]["fit"]
    print(f"{name} {args.axis}: {sw['n_frequencies']} frequencies, {sw['simulated_s']:.0f} s simulated in "
          f"{sw['wall_s']:.1f} s; fitted resonances {', '.join(f'{v:.2f}' for v in feats['resonances_hz'])} Hz, "
          f"anti-resonances {', '.join(f'{v:.2f}' for v in feats['antiresonances_hz'])} Hz (the curve's peaks and "
          f"dips); phase lag {report['phase_lag_deg']:.1f} deg; validation NRMSE {report['validation']['nrmse']:.3f}, "
          f"lead {report['validation']['lead_deg']:.1f} deg")
    print(f"  fitted factors (undamped natural frequencies, not the curve's extrema): poles "
          f"{', '.join(f'{v:.3f}' for v in report['poles_hz'])} Hz, zeros "
          f"{', '.join(f'{v:.3f}' for v in report['zeros_hz'])} Hz")
    lo, hi = (1e6 * v for v in sw["output_amplitude_m_min_max"])
    print(f"  output {lo:.0f}-{hi:.0f} um against the {1e6 * sw['target_amplitude']:.0f} um target (each frequency's "
          f"current set from the gain at the one before, eq 3.7; a coarser grid strays further)")
    for key, what in (("unsettled_hz", f"did not settle within the longest wait ({sw['max_settle_s']:g} s)"),
                      ("at_current_limit_hz", "ran at the current limit, below the target amplitude")):
        if sw[key]:
            n_f = len(sw[key])
            print(f"  warning: {n_f} frequenc{'ies' if n_f != 1 else 'y'} {what}: "
                  f"{', '.join(f'{v:g}' for v in sw[key][:8])}{' ...' if n_f > 8 else ''} Hz")
    print(f"  wrote {out}")
    return 0


def _backtracked(report: dict) -> str:
    """How the acceleration ILC's step shrank, for its summary line ('' if it never did)."""
    gain, final = report.get("learning_gain"), report.get("final_learning_gain")
    if gain is None or final is None or final >= gain:
        return ""
    if report.get("stopped_early"):
        return f"; stopped: no step down to gain {2 * final:.3g} improved on it"
    return f"; step halved to gain {final:.3g} after iterations that did not improve"


def _kept(report: dict) -> str:
    """Why the acceleration ILC kept an iteration other than its lowest-error one, for its summary line ('' if it
    did not)."""
    if not report.get("kept_for_targets"):
        return ""
    return (f", the lowest-error one whose replay meets the targets; iteration {report['lowest_error_iteration']}'s "
            f"missed them")


def _model_update(report: dict) -> str:
    """What the acceleration ILC's model update did, for its summary line ('' if none was asked for)."""
    update, skipped = report.get("model_update_iteration"), report.get("model_update_skipped")
    if update is not None:
        return f"; model: the twin measured after iteration {update}"
    return "" if skipped is None else f"; model: the linearization kept, {skipped}"


def cmd_ilc(args) -> int:
    setup = ld.prepare_ilc(args.scene, args.reference_acc, method=args.method, iterations=args.iterations,
                           condition=not args.no_condition, highpass_hz=args.highpass_hz, taper_s=args.taper_s,
                           friction=not args.no_friction, model_update=args.model_update)
    name = scene_name(args.scene)
    out = run_dir(args.out, f"ilc-{name}", "ilc.json")
    if setup.conditioning is not None:
        print(f"{name}: {describe_conditioning(setup.conditioning)}")
    with partial_on_stop(out / "ilc.json", "ILC"):
        run = ld.run_ilc(setup, progress=not args.quiet)
    disturbance_cache.store(setup, run["result"].current_a)  # a scenario run on the same record reads it back
    report = {**ld.ilc_report(run, name), **scene_file(args.scene), "reference_csv": str(args.reference_acc)}
    # every warning the summary prints, kept with the run for a script to read
    stalled, replay_warnings = ld.no_progress_warning(report), ld.replay_warnings(report)
    report["warnings"] = ([] if stalled is None else [stalled]) + replay_warnings
    for fname, text in setup.reference_files().items():
        write_atomic(out / fname, text)
    # times relative to the record: the lead-in before it is negative
    write_atomic(out / "current.csv", current_csv_text(setup.record_time(), run["result"].current_a))
    save_figure(ld.ilc_figure(run, f"{name}: {args.method} ILC"), out / "ilc.png")
    write_results(out / "ilc.json", report)
    err = report["rms_error_mps2"] if args.method == "acceleration" else report["rms_error_m"]
    unit = "m/s^2" if args.method == "acceleration" else "m"
    best = report.get("best_iteration")
    n = report["iterations"]
    low = report.get("lowest_error_iteration", best)
    # the learning runs' errors beside each other; the open-loop check (the current brought to rest at both ends)
    # is another run, said apart
    learnt = (f"{err[0]:.4g} {unit} at iteration 0" if n == 1 else
              f"{err[0]:.4g} at iteration 0, {err[n - 1]:.4g} {unit} at iteration {n - 1}" if low is None else
              f"{err[0]:.4g} at iteration 0, lowest {err[low]:.4g} {unit} at iteration {low}")
    rest = ", its current brought to rest at both ends" if args.method == "acceleration" else ""
    print(f"{name}: {args.method} ILC over {n} {'iteration (0' if n == 1 else f'iterations (0-{n - 1}'}): RMS error "
          f"{learnt}; the open-loop check{'' if best is None else f' of the one kept (iteration {best}{_kept(report)})'}"
          f"{rest}: {err[-1]:.4g} {unit}{_model_update(report)}{_backtracked(report)}")
    if stalled is not None:
        print(f"  {stalled}")
    for a in report["open_loop_replay"]:
        # the targets are on the acceleration; the displacement beside the record's, as a fab engineer reads it
        print(f"  {ld.replay_axis_line(a, report)}")
    for warning in replay_warnings:
        print(f"  {warning}")
    hint = None if args.model_update or args.method != "acceleration" else ld.model_update_hint(report, "--model-update")
    if hint is not None:
        print(f"  {hint}")
    print(f"  wrote {out}")
    return 0


#: the longest reference `oht-twin reference` writes [samples]: 1000 s at 10 kHz, far past what an ILC learns
MAX_REFERENCE_SAMPLES = 1e7


def cmd_reference(args) -> int:
    for option, value in (("--duration", args.duration), ("--fs", args.fs)):
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{option} {value:g} must be a number > 0")
    if not (args.duration * args.fs <= MAX_REFERENCE_SAMPLES):
        raise InputError(f"--duration {args.duration:g} s at --fs {args.fs:g} Hz is more than "
                         f"{MAX_REFERENCE_SAMPLES:.0e} samples: split the record")
    t, acc = oht_reference(args.seed, kind=args.kind, duration_s=args.duration, fs_hz=args.fs, axes=args.axes,
                           hand_unit_peak_m=args.hand_unit_peak_um * 1e-6)
    out = run_dir(args.out, f"reference-{args.kind}-{args.seed}", None)
    path = write_atomic(out / "reference_acc.csv", reference_csv_text(t, acc))
    print(f"OHT reference ({args.kind}) seed {args.seed}: {len(t)} samples at {args.fs:g} Hz, peaks "
          f"{', '.join(f'{v:.2f}' for v in abs(acc).max(axis=0))} m/s^2 ({args.axes}); wrote {path}")
    return 0


#: the shortest observer step [s]: a 1 MHz loop, 100 times the testbed's; at 1e-12 s ZOH's sections overflow
OBSERVER_MIN_DT_S = 1e-6


def cmd_observer(args) -> int:
    if args.method not in METHODS:
        raise InputError(f"--method {args.method!r} must be one of {', '.join(METHODS)}")
    if args.dt is not None and not (OBSERVER_MIN_DT_S <= args.dt < 1e-2):
        raise InputError(f"--dt {args.dt:g} s must be from {OBSERVER_MIN_DT_S:g} s to below 0.01 s (a loop of 1 MHz "
                         f"to 100 Hz; faster, the sections' coefficients lose their digits)")
    if args.q is not None and not (math.isfinite(args.q) and args.q > 0):
        raise InputError(f"--q {args.q} rad/s must be > 0")
    if args.eq is not None:
        if args.eq not in ("4.1", "4.7"):
            raise InputError(f"--eq {args.eq!r}: the thesis' observers are eq 4.1 and eq 4.7")
        if args.q is not None:
            raise InputError("--q sets the low-pass of a --scene observer; eq 4.1 / 4.7 carry the thesis' own")
        tf, dt, source = THESIS_TFS[args.eq].tf, args.dt or LOOP_DT_S, f"eq {args.eq} (free gain = 1)"
        scale = "at the thesis' gain 1"
        output_unit = f"the thesis' own (eq {args.eq} as printed, its free gain 1; not stated in SI)"
    else:
        model = load_model(args.scene)
        q = args.q or (OBSERVER_Q_FOUP_RAD_S if has_foup(model) else OBSERVER_Q_HAND_UNIT_RAD_S)
        try:
            params = lumped_parameters(model, "x", home_qpos(model))
        except KeyError as exc:  # a scene of another layout: the lumped model's parts are named
            raise SceneError(f"{args.scene}: the observer inverts the testbed's lumped model, and this scene has "
                             f"{exc.args[0]}") from None
        nominal = transfer_function_311(params)
        dt = args.dt or float(model.opt.timestep)
        if not q < math.pi / dt:
            raise InputError(f"--q {q:g} rad/s must be below the observer's Nyquist frequency ({math.pi / dt:.0f} rad/s)")
        tf = observer_tf(nominal, q)
        source = f"{scene_name(args.scene)}: lumped X1/F inverted, Q = ({q:g}/(s+{q:g}))^r, output N per m"
        scale = "re 1 N/m"
        output_unit = "N per m (the force on the hand unit [N] per metre of hand-unit displacement)"
    disc = discretize(tf, dt, args.method)
    if not all(math.isfinite(v) for part in (disc.sos, disc.b, disc.a) for v in part.ravel()):
        raise InputError(f"the {args.method} observer at --dt {dt:g} s has coefficients that are not finite numbers")
    folder = None if args.out is None else run_dir(args.out, "observer", "observer.json")
    out = {**disc.to_json(), "source": source, "output_unit": output_unit}
    print(json.dumps(out))
    if folder is not None:
        write_results(folder / "observer.json", out)
        save_figure(observer_bode.observer_bode_figure(tf, disc, f"{source}; {args.method}", scale), folder / "bode.png")
        print(f"  wrote {folder / 'observer.json'} and {folder / 'bode.png'}", file=sys.stderr)
    return 0


def cmd_view(args) -> int:
    path = Path(args.path)
    if not path.is_file():
        raise InputError(f"{path}: no such recording file")
    if path.suffix != ".rrd":
        raise InputError(f"{path}: not an .rrd recording file")
    with path.open("rb") as fh:
        if not fh.read(3) == b"RRF":  # rerun's file header (RRF2 as this rerun writes it)
            raise InputError(f"{path}: not a rerun recording (it does not start with rerun's RRF header; empty or "
                             f"another file renamed?)")
    try:
        ipaddress.ip_address(args.bind)
    except ValueError:
        raise InputError(f"--bind {args.bind!r} must be an IP address to listen on (127.0.0.1, 0.0.0.0, ::)") from None
    exe = rerun_executable()
    if exe is None:
        raise InputError("the rerun viewer is neither beside this Python nor on PATH (it comes with rerun-sdk: "
                         "pip install -e .)")
    if not args.web and not has_display():
        raise InputError("no display to open the native viewer on (DISPLAY / WAYLAND_DISPLAY unset): "
                         f"oht-twin view {path} --web serves it to a browser")
    # rerun's own default is 0.0.0.0: both viewers listen on loopback unless the user binds elsewhere
    cmd = [exe, "--bind", args.bind, str(path)]
    if args.web:
        cmd = [exe, "--web-viewer", "--bind", args.bind, str(path)]
    return subprocess.call(cmd)


def rerun_executable() -> str | None:
    """The ``rerun`` CLI that came with this interpreter's rerun-sdk (beside ``sys.executable``, found in a venv
    that is not activated), else the one on PATH, else None."""
    beside = Path(sys.executable).with_name("rerun.exe" if sys.platform.startswith("win") else "rerun")
    return str(beside) if beside.is_file() else shutil.which("rerun")


def has_display(env=None, platform: str | None = None) -> bool:
    """Whether a native window can open: always on macOS and Windows, on Linux/BSD only with an X11 or
    Wayland display in ``env`` (default ``os.environ``); ``platform`` defaults to ``sys.platform``."""
    env = os.environ if env is None else env
    platform = sys.platform if platform is None else platform
    if platform == "darwin" or platform.startswith("win"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def _calibrate_request(args) -> tuple[list, Path | None, tuple | None]:
    """``calibrate``'s scenes, its ``--out`` path and its ``--frf`` response ``(f_hz, response)``, each checked
    before any fit (one scene with either option; a copy never in ``models/``, never under another shipped scene's
    name; a shipped scene keeps the thesis' calibration)."""
    scenes = args.scenes or list(SCENES)
    if (args.frf or args.out) and len(scenes) != 1:
        raise InputError("--frf and --out calibrate one scene: name it (oht-twin calibrate foup_x --frf frf.csv --out "
                         "scene_foup_x.xml)")
    out = None if args.out is None else Path(args.out)
    if out is not None:
        if out.suffix != ".xml":
            raise InputError(f"--out {out}: a scene file ends in .xml")
        if not out.parent.is_dir():
            raise InputError(f"--out {out}: folder {out.parent} does not exist")
        named = out.stem.removeprefix("scene_") if out.stem.startswith("scene_") else None
        if named in SCENES and named != scene_name(scenes[0]):
            raise InputError(f"--out {out} names a copy of {named}, and it would hold {scene_name(scenes[0])}: "
                             f"compare and calibrate read a copy's scene off its name")
        if out.resolve().is_relative_to(MODELS_DIR):
            raise InputError(f"--out {out} is in the project's models folder, whose scenes include its files: write "
                             f"the copy elsewhere (a shipped scene is refitted to its thesis TF without --out)")
    if (args.frf is not None and out is None and not args.dry_run
            and any(resolve_scene(s).is_relative_to(MODELS_DIR) for s in scenes)):
        raise InputError(f"--frf on the shipped scene {scenes[0]} needs --out COPY.xml: the shipped scenes keep the "
                         f"thesis' calibration, which the tests and docs hold")
    if args.friction_lag_deg is not None and (args.frf is None or not 0 <= args.friction_lag_deg < 90):
        raise InputError(f"--friction-lag-deg {args.friction_lag_deg:g} goes with --frf and must be in [0, 90) deg")
    frf = None if args.frf is None else read_frf_csv(args.frf)
    for scene in scenes:
        load_model(scene)  # an unknown scene, or one with no thesis TF to fit to, is refused before any fit
        compare.thesis_eq(scene)
        if frf is not None:
            try:  # a response that misses the scene's band, too
                calibrate.target_response(scene, frf)
            except InputError as exc:
                raise InputError(f"{args.frf}: {exc}") from None
    return scenes, out, frf


def cmd_calibrate(args) -> int:
    scenes, out, frf = _calibrate_request(args)
    written = []
    try:
        for scene in scenes:
            _calibrate_one(args, scene, out, frf)
            written.append(scene_name(scene))
    except KeyboardInterrupt:  # each scene file is written whole or not at all: say which are which
        rest = [scene_name(s) for s in scenes[len(written):]]
        print(f"  interrupted: {', '.join(written) or 'no scene'} calibrated; {', '.join(rest)} not (each scene file "
              f"is written whole or not at all)", file=sys.stderr)
        raise
    return 0


def _calibrate_one(args, scene, out: Path | None, frf) -> None:
    """Fit one scene (to its thesis TF, or to ``frf``), print the fit, and write it (unless ``--dry-run``)."""
    if frf is None:
        vals, home = calibrate.calibrate(scene)
    else:
        vals, home = calibrate.calibrate(scene, frf=frf, friction_lag_deg=args.friction_lag_deg, verbose=False)
        for line in calibrate.frf_fit_lines(scene, args.frf, frf, vals, home, args.friction_lag_deg):
            print(line)
    if args.dry_run:
        print(f"  {scene_name(scene)}: --dry-run, nothing written")
    else:
        print(f"  wrote {calibrate.write_scene(scene, vals, home, out)}")
        if out is not None and scene_name(out) != scene_name(scene):
            print(f"  note: compare and calibrate find a copy's thesis TF by its name: this one is "
                  f"{scene_name(out)!r}, not scene_{scene_name(scene)}.xml")


def cmd_run(args, rest: list[str]) -> int:
    items = scenarios()
    if args.scenario in (None, "-h", "--help"):
        print(RUN_USAGE)
        width = max(len(k) for k in items)
        for name, desc in items.items():
            print(f"  {name:<{width}}  {desc}")
        return 0
    if args.scenario not in items:
        raise InputError(f"unknown scenario {args.scenario!r}; see oht-twin list ({', '.join(items)})")
    spec = importlib.util.spec_from_file_location(f"scenarios.{args.scenario}",
                                                  SCENARIOS_DIR / f"{args.scenario}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # the scenario's own parser names itself after sys.argv[0]: its usage and errors then read "oht-twin run NAME"
    argv0, sys.argv[0] = sys.argv[0], f"oht-twin run {args.scenario}"
    try:
        return module.main(rest)
    finally:
        sys.argv[0] = argv0


RUN_USAGE = ("usage: oht-twin run NAME [options]   (oht-twin run NAME --help: the scenario's options)\n\n"
             "scenarios:")


def _version() -> str:
    try:
        return importlib.metadata.version("oht-twin")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="oht-twin", description="MuJoCo twin of the OHT hand-unit/FOUP testbed")
    p.add_argument("--version", action="version", version=f"oht-twin {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    p.commands = sub.choices  # name -> the command's parser
    s = sub.add_parser("list", help="scenarios with one-line descriptions")
    s.set_defaults(func=cmd_list)
    s = sub.add_parser("compare", help="thesis TF (or --frf) vs lumped model vs twin: compare.json, bode.png, time_domain.png, "
                                           "amplitude.png (scenes with a FOUP)")
    s.add_argument("scene", help="scene file or short name (hand_unit_x, foup_x, foup_xy)")
    s.add_argument("--out", help="output folder (default runs/compare-<scene>-<timestamp>/)")
    s.add_argument("--seed", type=seed_value, default=0, help="seed of the time-domain force profile (default 0)")
    s.add_argument("--frf", help="compare with your testbed's measured response instead of the thesis TF: a CSV "
                                 "f_hz,mag,phase_deg in m/A, as sweep writes it (default: the thesis TF)")
    s.add_argument("--quiet", action="store_true", help="no progress lines")
    s.set_defaults(func=cmd_compare)
    s = sub.add_parser("sweep", help="lock-in sweep + TF fit of one axis: frf.csv, fit.json, bode.png, validation.png")
    s.add_argument("scene", help="scene file or short name")
    s.add_argument("--axis", default="x", help="x or y (y only in foup_xy; default x)")
    s.add_argument("--fmin", type=float, help=f"first frequency [Hz] (default {SWEEP_GRID_HAND_UNIT_HZ[0]:g})")
    s.add_argument("--fmax", type=float, help=f"last frequency [Hz] (default {SWEEP_GRID_HAND_UNIT_HZ[1]:g} without "
                                              f"FOUP, {SWEEP_GRID_FOUP_HZ[1]:g} with)")
    s.add_argument("--df", type=float, help=f"frequency step [Hz] (default {SWEEP_GRID_HAND_UNIT_HZ[2]:g})")
    s.add_argument("--amplitude-um", type=float, default=SWEEP_AMPLITUDE_M * 1e6,
                   help=f"hand-unit amplitude to hold [um] (default {SWEEP_AMPLITUDE_M * 1e6:g}, section 3.2.1)")
    s.add_argument("--friction", action="store_true", help="bearing friction on (the testbed as measured)")
    s.add_argument("--timestep", type=float, help="physics step for the sweep [s] (default: the scene's; 2e-4 "
                                                  "halves the time, friction off only)")
    s.add_argument("--seed", type=seed_value, default=0, help="seed of the validation excitation (default 0)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--out", help="output folder (default runs/sweep-<scene>-<axis>-<timestamp>/)")
    s.set_defaults(func=cmd_sweep)
    s = sub.add_parser("ilc", help="learn the disturbance current for a reference acceleration: current.csv, ilc.json")
    s.add_argument("scene", help="scene file or short name")
    s.add_argument("--reference-acc", required=True, help="CSV time_s,acc_x_mps2[,acc_y_mps2]")
    s.add_argument("--method", default="acceleration",
                   help="acceleration (section 3.3, the default) or displacement (App. D, the thesis' testbed "
                        "method: it follows the record's displacement below its critical frequency, 11 Hz on "
                        "hand_unit_x and 5 Hz with a FOUP, not its acceleration above it)")
    s.add_argument("--iterations", type=int, help="learning iterations (default acceleration 10 with friction, 6 without; displacement 3)")
    s.add_argument("--no-condition", action="store_true",
                   help="learn the record as it is (default: offset and drift removed, high-passed, tapered)")
    s.add_argument("--highpass-hz", type=float, default=HIGHPASS_HZ,
                   help=f"conditioning high-pass corner [Hz] (default {HIGHPASS_HZ:g}, Appendix D)")
    s.add_argument("--taper-s", type=float, default=TAPER_S,
                   help=f"conditioning taper at each end [s] (default {TAPER_S:g})")
    s.add_argument("--no-friction", action="store_true",
                   help="learn and check on the frictionless twin (default: bearing friction on, as the scenarios "
                        "play the current)")
    s.add_argument("--model-update", action="store_true",
                   help=f"after iteration {ld.MODEL_UPDATE_AT}, learn on the twin's measured response in 2-40 Hz instead "
                        "of its linearization, unless that iteration drives the FOUP onto its clamp ends (closer "
                        "replays of broadband records with friction; default off)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--out", help="output folder (default runs/ilc-<scene>-<timestamp>/)")
    s.set_defaults(func=cmd_ilc)
    s = sub.add_parser("reference", help="seeded synthetic OHT hand-unit acceleration: reference_acc.csv")
    s.add_argument("--kind", default=DEFAULT_KIND, choices=list(KINDS),
                   help="joint-rings (track joints ringing the suspension modes; the default) or broadband (the "
                        "thesis' description: no dominant frequency, motion changes, track gaps)")
    s.add_argument("--seed", type=seed_value, default=0,
                   help="seed of the reference (same seed, duration and rate, same reference: its noise is drawn "
                        "sample by sample, so another --fs or --duration draws another Y; default 0)")
    s.add_argument("--duration", type=float, default=4.0, help="length [s] (default 4)")
    s.add_argument("--fs", type=float, default=1000.0, help="sample rate [Hz] (default 1000)")
    s.add_argument("--axes", default="xy", help="x or xy (default xy)")
    s.add_argument("--hand-unit-peak-um", type=float, default=HAND_UNIT_PEAK_M * 1e6,
                   help=f"X displacement peak it implies [um] (default {HAND_UNIT_PEAK_M * 1e6:g})")
    s.add_argument("--out", help="output folder (default runs/reference-<seed>-<timestamp>/)")
    s.set_defaults(func=cmd_reference)
    s = sub.add_parser("observer", help="discrete disturbance observer coefficients as JSON (b, a, sos, dt)")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--eq", help="thesis observer: 4.1 or 4.7")
    g.add_argument("--scene", help="build from the scene's lumped model (X1/F)")
    s.add_argument("--method", required=True, help="tustin, zoh or matched")
    s.add_argument("--dt", type=float, help=f"sample period [s] (default {LOOP_DT_S:g}, the FPGA loop)")
    s.add_argument("--q", type=float, help=f"observer low-pass corner [rad/s] (default {OBSERVER_Q_HAND_UNIT_RAD_S:g}, "
                                           f"{OBSERVER_Q_FOUP_RAD_S:g} with a FOUP)")
    s.add_argument("--out", help="also write observer.json into this folder (the JSON always goes to stdout)")
    s.set_defaults(func=cmd_observer)
    s = sub.add_parser("calibrate", help="refit scenes' physical parameters to their thesis TFs (or to a measured "
                       "frequency response) and rewrite them")
    s.add_argument("scenes", nargs="*", help="scene short names or scene_<name>.xml files (default: all three)")
    s.add_argument("--frf", metavar="FRF.csv",
                   help="fit one scene to this measured response instead, f_hz,mag,phase_deg of the hand unit's X "
                        "position per actuation-VCA current [m/A] as oht-twin sweep writes it (default: the scene's "
                        "thesis TF)")
    s.add_argument("--friction-lag-deg", type=float, metavar="DEG",
                   help="with --frf: give the copy a bearing Coulomb friction that lags the response by DEG [deg] at "
                        "200 um (default 0: a measured response's friction is in its fitted dampers)")
    s.add_argument("--out", metavar="SCENE.xml", help="write one scene's calibrated copy here, one self-contained file "
                   "(default: rewrite the scene file in place)")
    s.add_argument("--dry-run", action="store_true",
                   help="fit and print, do not write the scene files (default: write)")
    s.set_defaults(func=cmd_calibrate)
    s = sub.add_parser("view", help="open a recording.rrd in the rerun viewer")
    s.add_argument("path", help="PATH.rrd")
    s.add_argument("--web", action="store_true", help="web viewer instead of the native one")
    s.add_argument("--bind", default="127.0.0.1", help="address the viewer listens on (default 127.0.0.1, loopback only; 0.0.0.0 for every interface)")
    s.set_defaults(func=cmd_view)
    s = sub.add_parser("run", help="run a scenario script (its own options follow its name)", add_help=False,
                       usage=RUN_USAGE.removeprefix("usage: "))
    s.add_argument("scenario", nargs="?", help="scenario name (oht-twin list)")
    s.set_defaults(func=cmd_run, passthrough=True)
    return p


def guarded(fn, *args) -> int:
    """``fn(*args)``, with refused input reported as one line on stderr and exit code 2.

    Refused: an unknown scene, an unwritable output, bad input (``InputError``), and a loop that diverges
    or limit-cycles (gains that make it unstable): the message says when and which signal, and
    ``results.json`` keeps the runs finished before it, marked partial. An interrupt (Ctrl-C) exits 130
    with one line. Scenario scripts run through this too (``python scenarios/NAME.py``).
    """
    try:
        code = fn(*args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's last flush
        return code
    except (SceneError, OutputError, InputError, DivergenceError) as exc:
        print(f"oht-twin: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # a run's result file says partial (twin.io.run_dir, twin.io.partial_on_stop)
        print("oht-twin: interrupted; what was finished is kept, and the result file of a run cut short says "
              "\"partial\": true", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of the output left (| head): stop as a Unix tool does, without a traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the interpreter's last flush would raise
        return 141


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    if rest and not getattr(args, "passthrough", False):
        # the command's own parser reports what it does not know, so that the line names the command
        parser.commands[args.command].error(f"unrecognized arguments: {' '.join(rest)}")
    if getattr(args, "passthrough", False):
        return guarded(args.func, args, rest)
    return guarded(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
