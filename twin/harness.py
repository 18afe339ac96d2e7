"""The scenario harness: the options the ``oht-twin run`` scenarios share, their checks, and a run's start.

A scenario script (``scenarios/NAME.py``) parses its options with :func:`scenario_parser` (plus its own),
then :func:`start` checks the request, makes the output folder and realizes the disturbance, in that order,
so bad input is refused before anything is written. Options become SI quantities here or in the scenario
script; the studies (:mod:`twin.studies`) take quantities, never command-line text.
"""
from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path
from typing import Callable

import numpy as np

from controllers.constants import CONTROL_FORCE_CONSTANT_N_PER_A
from controllers.dobc import PIGains
from controllers.lumped_model import lumped_ss
from controllers.stability import closed_loop
from controllers.stroke import GovernorSettings
from sysid.conditioning import describe as describe_conditioning
from sysid.reference import DEFAULT_KIND, KINDS
from twin import disturbance_cache, learn_disturbance
from twin.actuator import Actuator
from twin.arguments import Parser, seed_value
from twin.disturbance import MIN_PLAYED_S, keep_clamp_check, keep_record_check, plan_disturbance
from twin.errors import InputError
from twin.io import partial_on_stop, run_dir, write_atomic
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model


def scenario_parser(description: str, gains: bool = True, recording: bool = False) -> argparse.ArgumentParser:
    """The options every chapter-4 scenario takes (the contract's ``oht-twin run``); ``--gains`` only where
    there is a PI controller to take them (``gains``), ``--full-rate-recording`` where it writes a recording."""
    p = Parser(description=description)
    p.add_argument("--reference-acc", help="acceleration reference CSV (the disturbance is learnt by ILC)")
    p.add_argument("--current", help="disturbance current CSV, played as is")
    p.add_argument("--seed", type=seed_value, default=0, help="seed of the synthetic OHT reference (default 0)")
    p.add_argument("--kind", choices=list(KINDS),
                   help=f"kind of the synthetic OHT references (default {DEFAULT_KIND})")
    p.add_argument("--duration", type=float,
                   help=f"[s] of the disturbance to play from its start, where a learnt current rests "
                        f"{learn_disturbance.LEAD_S:g} s before its record begins (default: all of it)")
    p.add_argument("--no-condition", action="store_true",
                   help="learn a --reference-acc record as it is (default: offset and drift removed, high-passed, "
                        "tapered, as `oht-twin ilc`)")
    p.add_argument("--highpass-hz", type=float, help="conditioning high-pass of a --reference-acc record [Hz] "
                                                     "(default 1, Appendix D)")
    p.add_argument("--taper-s", type=float, help="conditioning taper of a --reference-acc record at each end [s] "
                                                 "(default 0.2)")
    p.add_argument("--ilc-model-update", action="store_true",
                   help="the ILC learns on the twin's measured response after iteration 3, as `oht-twin ilc "
                        "--model-update` (default off)")
    if gains:
        p.add_argument("--gains", help="PI gains of the scenario's controllers as the thesis prints them (error in "
                                       "um -> current in A): KP_HU,KI_HU,KP_MM,KI_MM[,KD_MM] (KD_MM in A per um/s)")
    if recording:
        p.add_argument("--full-rate-recording", action="store_true",
                       help="recording.rrd with every sample (default: min/max per 2 ms, every peak kept, ~1/10 "
                            "the size)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--out", help="output folder (default runs/<scenario>-<timestamp>/)")
    return p


#: the most seeds one option takes: each is at least one run of seconds, and a range's typo (0-100000000) would
#: otherwise be planned in memory before anything is said
MAX_SEEDS = 10000


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"0,5,7"`` or inclusive ranges ``"10-29,40"`` -> non-negative seeds, in order, each once, at most
    :data:`MAX_SEEDS`; bad text raises ``InputError`` naming ``option``."""
    spans = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            spans.append(range(int(lo), int(hi if sep else lo) + 1))
            if not spans[-1]:
                raise ValueError
    except ValueError:
        raise InputError(f"{option} {text!r}: expected non-negative integers or ranges like 10-29, "
                         f"comma-separated") from None
    covered, reach = 0, -1  # the seeds the ranges cover together, counted before any is listed
    for span in sorted(spans, key=lambda r: r.start):
        covered += max(0, span.stop - max(span.start, reach + 1))
        reach = max(reach, span.stop - 1)
    if covered > MAX_SEEDS:
        raise InputError(f"{option} {text!r} asks for {covered} seeds, more than {MAX_SEEDS} (each one run or more)")
    return list(dict.fromkeys(s for span in spans for s in span))  # in order, each once


def parse_gains(text: str | None) -> PIGains | None:
    """``--gains`` -> :class:`controllers.dobc.PIGains` (SI), or None; bad values raise ``InputError``."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"--gains {text!r}: expected 4 or 5 comma-separated numbers") from None
    if len(values) not in (4, 5):
        raise InputError(f"--gains {text!r}: expected KP_HU,KI_HU,KP_MM,KI_MM[,KD_MM], got {len(values)} values")
    try:
        return PIGains.from_thesis(*values)
    except ValueError as exc:
        raise InputError(f"--gains {text!r}: {exc}") from None


def parse_numbers(text: str | None, option: str, default, scale: float = 1.0) -> tuple[float, ...]:
    """``"0.1,1.25"`` -> values times ``scale`` (``default`` as is when ``text`` is None); each must be finite
    and > 0 (``InputError`` naming ``option`` otherwise)."""
    if text is None:
        return tuple(default)
    try:
        values = tuple(float(v) * scale for v in text.split(","))
    except ValueError:
        raise InputError(f"{option} {text!r}: expected comma-separated numbers") from None
    bad = [v for v in values if not (np.isfinite(v) and v > 0)]
    if bad:
        raise InputError(f"{option} {text!r}: every value must be finite and > 0")
    return values


def parse_grid(items: list[str] | None, allowed, option: str = "--grid") -> dict[str, list[float]]:
    """``["a=1,2", "b=3"]`` -> ``{"a": [1.0, 2.0], "b": [3.0]}`` in the order given; a name not in ``allowed``,
    given twice, values that are not numbers or a value given twice raise ``InputError`` naming ``option``."""
    grid: dict[str, list[float]] = {}
    for item in items or []:
        name, sep, values = item.partition("=")
        if not sep or name not in allowed:
            raise InputError(f"{option} {item!r}: expected NAME=V1,V2,... with NAME one of {', '.join(allowed)}")
        if name in grid:
            raise InputError(f"{option} {item!r}: {name} given twice")
        try:
            grid[name] = [float(v) for v in values.split(",")]
        except ValueError:
            raise InputError(f"{option} {item!r}: values must be numbers") from None
        if len(set(grid[name])) < len(grid[name]):  # each point would run twice
            raise InputError(f"{option} {item!r}: a value given twice")
    return grid


def add_actuator_arguments(p: argparse.ArgumentParser) -> None:
    """``--force-n``, ``--stroke-mm``, ``--moving-mass-kg`` (defaults: the thesis' VCA)."""
    d = Actuator()
    p.add_argument("--force-n", type=float, default=d.force_n, help=f"actuator peak force [N] (default {d.force_n:g})")
    p.add_argument("--stroke-mm", type=float, default=d.stroke_m * 1e3,
                   help=f"actuator half-stroke [mm] (default {d.stroke_m * 1e3:g})")
    p.add_argument("--moving-mass-kg", type=float, default=d.moving_mass_kg,
                   help=f"actuator moving mass [kg] (default {d.moving_mass_kg:g})")


def add_bound_step_argument(p: argparse.ArgumentParser, default_s: float) -> None:
    """``--bound-dt-ms``: the step of the optimal bound's LP (default ``default_s`` [s])."""
    p.add_argument("--bound-dt-ms", type=float, default=default_s * 1e3,
                   help=f"step of the bound's LP [ms] (default {default_s * 1e3:g})")


def bound_step_s(args: argparse.Namespace) -> float:
    """The checked ``--bound-dt-ms`` in seconds (``InputError`` outside 0.1-20 ms)."""
    dt_ms = args.bound_dt_ms
    if not (np.isfinite(dt_ms) and 0.1 <= dt_ms <= 20):
        raise InputError(f"--bound-dt-ms {dt_ms!r} must be in [0.1, 20] ms")
    return dt_ms * 1e-3


def actuator_from_args(args: argparse.Namespace) -> Actuator:
    """The checked :class:`twin.actuator.Actuator` of :func:`add_actuator_arguments` (bad values raise
    ``InputError``)."""
    return Actuator(force_n=args.force_n, stroke_m=args.stroke_mm * 1e-3, moving_mass_kg=args.moving_mass_kg)


def controller_actuator(args: argparse.Namespace) -> Actuator:
    """:func:`actuator_from_args` for a controller, which needs some force and more stroke than its stroke governor
    keeps free before each end stop (``InputError`` otherwise)."""
    act = actuator_from_args(args)
    if act.force_n <= 0:
        raise InputError(f"--force-n {args.force_n!r} must be > 0 for a controller")
    check_controller_stroke(act.stroke_m, f"--stroke-mm {args.stroke_mm:g}")
    return act


def check_controller_stroke(stroke_m: float, what: str) -> None:
    """Refuse (``InputError`` naming ``what``) a stroke [m] no larger than the stroke governor's margin: a
    controller keeps that much free before each end stop, and would have no stroke left to act with."""
    margin = GovernorSettings().margin_m
    if not stroke_m > margin:
        raise InputError(f"{what}: a controller's stroke governor keeps {margin * 1e3:g} mm free before each end "
                         f"stop; give a stroke above that")


def check_stable(model, controllers: dict) -> None:
    """Refuse (``InputError``) controllers whose linear law is unstable on the scene's lumped model (X; Y
    mirrors it), naming the controller and the unstable pole: a saturated actuator would keep such a loop
    bounded, so a run would only show a limit cycle."""
    plant = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[[0, 1], [1]]  # F_ctrl -> x_hu, stroke
    for name, ctl in controllers.items():
        st = closed_loop(plant, ctl, CONTROL_FORCE_CONSTANT_N_PER_A)
        if not st.stable:
            raise InputError(f"--gains make {name} unstable on the scene's lumped model ({st.describe()}); "
                             "nothing was run")


def check_disturbance_options(args: argparse.Namespace) -> None:
    """Refuse (``InputError`` naming the options) ``--current`` with ``--reference-acc``, ``--kind`` with either
    (it names the kind of the synthetic references), conditioning options without a record and a ``--duration``
    that is not > 0, before the disturbance is planned (``args`` is left as parsed: it may be checked again)."""
    current, record = getattr(args, "current", None), getattr(args, "reference_acc", None)
    if current is not None and record is not None:
        raise InputError("give --current or --reference-acc, not both")
    kind = getattr(args, "kind", None)
    if kind is not None and (current is not None or record is not None):
        raise InputError(f"--kind {kind} is the kind of the synthetic references: not with "
                         f"{'--current' if current is not None else '--reference-acc'}")
    conditioning_options(args)
    duration = getattr(args, "duration", None)
    if duration is not None and not (np.isfinite(duration) and duration >= MIN_PLAYED_S):
        raise InputError(f"--duration {duration} s must be >= {MIN_PLAYED_S:g} s")


def controller_file(path: str | Path) -> tuple[str, Callable]:
    """A controller of the user's own: a Python file that defines ``make(model, axes) -> controller`` (and
    optionally ``NAME``, default the file's stem). Refused (``InputError``, one line) if the file cannot be read or
    run, or defines no ``make``. The controller needs ``reset(batch)`` and ``step(x_hu, x_mm) -> current``
    (:func:`twin.closed_loop.run`)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such Python file (a controller file defines make(model, axes))")
    if path.suffix != ".py":
        raise InputError(f"{path}: not a Python file (a controller file is NAME.py and defines make(model, axes))")
    spec = importlib.util.spec_from_file_location(f"oht_twin_own_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # a module of its own (dataclasses and postponed annotations look it up)
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # the user's code: say where it failed, in one line
        del sys.modules[spec.name]
        why = (f"it called sys.exit({exc.code})" if isinstance(exc, SystemExit) else f"{type(exc).__name__}: {exc}")
        raise InputError(f"{path}: running the file failed: {why}") from None
    make = getattr(module, "make", None)
    if not callable(make):
        raise InputError(f"{path}: defines no make(model, axes) -> controller")
    name = getattr(module, "NAME", path.stem)
    if not (isinstance(name, str) and name.isidentifier()):
        raise InputError(f"{path}: NAME {name!r} must be a plain name (letters, digits, _)")
    return name, make


def controller_files(paths) -> dict[str, Callable]:
    """:func:`controller_file` of each of ``paths``: ``{NAME: make}``; two files of the same NAME are refused
    (``InputError`` naming both)."""
    own, source = {}, {}
    for path in paths:
        name, make = controller_file(path)
        if name in own:
            raise InputError(f"--controller-file: {source[name]} and {path} both give the controller NAME {name!r}: "
                             "rename one")
        own[name], source[name] = make, path
    return own


def reference_kind(args: argparse.Namespace) -> str:
    """The kind of the synthetic references asked for (``--kind``), :data:`DEFAULT_KIND` if none was given."""
    return getattr(args, "kind", None) or DEFAULT_KIND


def seed_name(kind: str, seed: int) -> str:
    """A synthetic reference's name in results: ``seed 7``, ``broadband seed 7`` for another kind than
    :data:`DEFAULT_KIND` (so a shaped-DOBC filter trained on one kind is not taken as trained on another's seed)."""
    return f"seed {seed}" if kind == DEFAULT_KIND else f"{kind} seed {seed}"


def seed_plans(args: argparse.Namespace, scene, seeds) -> dict:
    """``{seed_name: plan}`` of the synthetic references ``seeds`` on ``scene``, of the kind asked for
    (:func:`reference_kind`), learnt with ``--ilc-model-update`` if given and cut to ``--duration``
    (:func:`twin.disturbance.plan_disturbance`)."""
    kind = reference_kind(args)
    return {seed_name(kind, s): plan_disturbance(scene, seed=s, duration_s=args.duration, kind=kind,
                                                 model_update=getattr(args, "ilc_model_update", False))
            for s in seeds}


def conditioning_options(args: argparse.Namespace) -> dict:
    """The conditioning options given on the command line (:func:`scenario_parser`), for
    :func:`twin.disturbance.plan_disturbance`; refused (``InputError``) without a ``--reference-acc``."""
    given = {k: v for k, v in (("highpass_hz", getattr(args, "highpass_hz", None)),
                               ("taper_s", getattr(args, "taper_s", None))) if v is not None}
    if getattr(args, "no_condition", False):
        if given:
            raise InputError("--no-condition learns the record as it is: --highpass-hz / --taper-s do not apply")
        given["condition"] = False
    if given and getattr(args, "reference_acc", None) is None:
        raise InputError("--no-condition / --highpass-hz / --taper-s condition a --reference-acc record only")
    return given


def start(args: argparse.Namespace, scene: str, name: str, controllers=None):
    """Check the request, then make the output folder and the disturbance (in that order).

    ``args.pi_gains`` is set to the parsed ``--gains`` (SI :class:`controllers.dobc.PIGains`, or None);
    given gains, ``controllers(model, gains) -> {name: controller}`` are checked stable first.

    Returns
    -------
    model : mujoco.MjModel
        The scene with bearing friction on (the testbed as it is).
    dist : twin.disturbance.Disturbance
    out : Path
    """
    model = load_model(scene, friction=True)
    check_disturbance_options(args)
    args.pi_gains = parse_gains(getattr(args, "gains", None))
    if args.pi_gains is not None and controllers is not None:
        check_stable(model, controllers(model, args.pi_gains))
    plan = plan_disturbance(scene, current_csv=args.current, reference_csv=args.reference_acc, seed=args.seed,
                            duration_s=args.duration, kind=reference_kind(args),
                            conditioning=conditioning_options(args),
                            model_update=getattr(args, "ilc_model_update", False))
    out = run_dir(args.out, name)
    setup = plan.ilc_setup
    if setup is not None and setup.conditioning is not None:
        print(describe_conditioning(setup.conditioning))
    if setup is not None and plan.reference_text is None and (hit := disturbance_cache.cached(setup)) is not None:
        print(f"the record's ILC current, learnt before, is read from the cache ({hit})")
    with partial_on_stop(out / "results.json", "learning the disturbance"):
        dist = plan.realize(progress=not getattr(args, "quiet", False))
    if setup is not None:  # a user's record: kept as given and as learnt
        for fname, text in setup.reference_files().items():
            write_atomic(out / fname, text)
    # a user's record: whether the twin reproduces it, as `oht-twin ilc` says; any other disturbance: whether its
    # open loop reaches the FOUP's clamp ends. An earlier run's check in a reused folder would read as this run's
    (out / "disturbance.json").unlink(missing_ok=True)
    if dist.replay is not None:  # as `oht-twin ilc` prints it, for a current learnt here or read from the cache
        print(f"the record's open-loop replay on the twin: {learn_disturbance.replay_line(dist.replay)}")
        if len(dist.t) < len(setup.t):
            print(f"  the runs play its first {len(dist.t) * plan.dt:.3g} s of {len(setup.t) * plan.dt:.3g} s (--duration); "
                  f"the replay is of all of it")
    hint = None
    if dist.replay is not None and setup is not None and not setup.model_update:
        hint = learn_disturbance.model_update_hint(dist.replay, "--ilc-model-update")
    for warning in (keep_record_check(dist, out), keep_clamp_check(model, dist, out), hint):
        if warning is not None:
            print(warning)
    if dist.reference_text is not None:
        write_atomic(out / "reference_acc.csv", dist.reference_text)
    return model, dist, out
