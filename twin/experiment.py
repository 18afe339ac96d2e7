"""What every chapter-4 scenario shares: its disturbance and its peak metrics.

The disturbance is a coil-current profile for the actuation VCAs: a user's ``--current`` CSV as is, or the
ILC current that reproduces an acceleration reference (a user's ``--reference-acc`` CSV, or the seeded
synthetic OHT reference). ``results.json`` follows the contract: ``runs.<run>.<signal>`` = peak,
``metrics.<signal>`` = open/closed peaks and reduction for the scenario's main controller.
"""
from __future__ import annotations

import argparse
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sysid.csvio import read_current_csv, reference_csv_text, resample
from sysid.plant import InputError
from sysid.reference import oht_reference
from twin.closed_loop import Run
from twin.io import write_atomic


@dataclass
class Disturbance:
    t: np.ndarray  # [s] on the scene's step
    current_a: np.ndarray  # (n, n_axes)
    axes: str
    source: str
    reference_text: str | None = None  # the synthetic reference, for the scenario to keep with its results


@dataclass
class DisturbancePlan:
    """A checked disturbance request; :meth:`realize` does the work (the ILC, if one is needed)."""

    scene: object
    axes: str
    dt: float
    duration_s: float | None
    source: str
    played: Disturbance | None = None  # a current CSV: ready as is
    ilc_setup: object = None
    reference_text: str | None = None

    def realize(self, progress: bool = False) -> Disturbance:
        """The disturbance: the played CSV, or the ILC's current (read back from
        :mod:`twin.disturbance_cache` when this scene and reference were learnt before)."""
        from twin.disturbance_cache import learnt_current

        dist = self.played
        if dist is None:
            cur = learnt_current(self.ilc_setup, progress=progress)
            dist = Disturbance(self.ilc_setup.t, cur, self.axes, self.source, self.reference_text)
        if self.duration_s is not None:
            n = int(round(self.duration_s / self.dt))
            dist = Disturbance(dist.t[:n], dist.current_a[:n], dist.axes, dist.source, dist.reference_text)
        return dist


def plan_disturbance(scene, *, current_csv: str | Path | None = None, reference_csv: str | Path | None = None,
                     seed: int = 0, duration_s: float | None = None) -> DisturbancePlan:
    """Check the scenario's disturbance request before any work (bad input raises ``InputError``).

    Parameters
    ----------
    current_csv, reference_csv : path, optional
        At most one: a current profile to play, or an acceleration reference to learn it from by ILC.
        Neither: the seeded synthetic OHT reference.
    seed : int
        Seed of the synthetic reference.
    duration_s : float, optional
        Length the scenario needs [s]; a profile shorter than that is refused.
    """
    from twin import learn_disturbance as ld
    from twin.scenes import load_model

    if current_csv is not None and reference_csv is not None:
        raise InputError("give --current or --reference-acc, not both")
    if duration_s is not None and not (np.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"--duration {duration_s} s must be > 0")
    model = load_model(scene)
    axes = ld.driven_axes(model)
    dt = float(model.opt.timestep)
    if current_csv is not None:
        t, cur, cur_axes = read_current_csv(current_csv)
        if cur_axes != axes:
            raise InputError(f"{current_csv}: has columns for axes {cur_axes!r}, the scene drives {axes!r}")
        grid, cur = resample(t, cur, dt)
        plan = DisturbancePlan(scene, axes, dt, duration_s, str(current_csv),
                               played=Disturbance(grid, cur, axes, str(current_csv)))
        length = grid[-1] + dt
    else:
        text = None
        with tempfile.TemporaryDirectory() as tmp:
            if reference_csv is None:
                t, acc = oht_reference(seed, axes=axes)
                text = reference_csv_text(t, acc)
                reference_csv = write_atomic(Path(tmp) / "reference_acc.csv", text)
                source = f"ILC of the synthetic OHT reference, seed {seed}"
            else:
                source = f"ILC of {reference_csv}"
            setup = ld.prepare_ilc(scene, reference_csv)
        plan = DisturbancePlan(scene, axes, dt, duration_s, source, ilc_setup=setup, reference_text=text)
        length = setup.t[-1] + dt
    if duration_s is not None and length < duration_s - 1e-9:
        raise InputError(f"{plan.source}: lasts {length:g} s, the scenario needs {duration_s:g} s")
    return plan


def scenario_parser(description: str, gains: bool = True) -> argparse.ArgumentParser:
    """The options every chapter-4 scenario takes (the contract's ``oht-twin run``); ``--gains`` only where
    there is a PI controller to take them (``gains``)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--reference-acc", help="acceleration reference CSV (the disturbance is learnt by ILC)")
    p.add_argument("--current", help="disturbance current CSV, played as is")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic OHT reference")
    p.add_argument("--duration", type=float, help="[s] of the disturbance to play (default: all of it)")
    if gains:
        p.add_argument("--gains", help="PI gains of the scenario's controllers as the thesis prints them (error in "
                                       "um -> current in A): KP_HU,KI_HU,KP_MM,KI_MM[,KD_MM] (KD_MM in A per um/s)")
    p.add_argument("--out", help="output folder (default runs/<scenario>-<timestamp>/)")
    return p


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """``"0,5,7"`` or inclusive ranges ``"10-29,40"`` -> non-negative seeds, in order, each once; bad text
    raises ``InputError`` naming ``option``."""
    seeds = []
    try:
        for part in text.split(","):
            lo, sep, hi = part.strip().partition("-")
            span = range(int(lo), int(hi if sep else lo) + 1)
            if not span:
                raise ValueError
            seeds += [s for s in span if s not in seeds]
    except ValueError:
        raise InputError(f"{option} {text!r}: expected non-negative integers or ranges like 10-29, "
                         f"comma-separated") from None
    return seeds


def parse_gains(text: str | None):
    """``--gains`` -> :class:`controllers.dobc.PIGains` (SI), or None; bad values raise ``InputError``."""
    from controllers.dobc import PIGains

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


def run_each(makers: dict, out: Path, extra: dict) -> dict[str, Run]:
    """Run ``makers`` (name -> callable returning a :class:`Run`) in order.

    If one diverges or the user interrupts, ``results.json`` gets the peaks of the runs finished so far,
    ``"partial": true`` and what stopped it, and the exception goes on (the CLI reports it).
    """
    from twin.io import partial_on_stop

    runs: dict[str, Run] = {}
    for name, make in makers.items():
        with partial_on_stop(out / "results.json", name, lambda: {"runs": {k: peaks(r) for k, r in runs.items()},
                                                                  **extra}):
            runs[name] = make()
    return runs


def check_stable(model, controllers: dict) -> None:
    """Refuse (``InputError``) controllers whose linear law is unstable on the scene's lumped model (X; Y
    mirrors it), naming the controller and the unstable pole: a saturated actuator would keep such a loop
    bounded, so a run would only show a limit cycle."""
    from controllers.dobc import FORCE_CONSTANT_N_PER_A
    from controllers.lumped_model import lumped_ss
    from controllers.stability import closed_loop
    from twin.parameters import lumped_parameters
    from twin.scenes import home_qpos

    plant = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[[0, 1], [1]]  # F_ctrl -> x_hu, stroke
    for name, ctl in controllers.items():
        st = closed_loop(plant, ctl, FORCE_CONSTANT_N_PER_A)
        if not st.stable:
            raise InputError(f"--gains make {name} unstable on the scene's lumped model ({st.describe()}); "
                             "nothing was run")


def start(args: argparse.Namespace, scene: str, name: str, controllers=None):
    """Check the request, then make the output folder and the disturbance (in that order).

    ``args.pi_gains`` is set to the parsed ``--gains`` (SI :class:`controllers.dobc.PIGains`, or None);
    given gains, ``controllers(model, gains) -> {name: controller}`` are checked stable first.

    Returns
    -------
    model : mujoco.MjModel
        The scene with bearing friction on (the testbed as it is).
    dist : Disturbance
    out : Path
    """
    from twin.io import partial_on_stop, run_dir
    from twin.scenes import load_model

    model = load_model(scene, friction=True)
    args.pi_gains = parse_gains(getattr(args, "gains", None))
    if args.pi_gains is not None and controllers is not None:
        check_stable(model, controllers(model, args.pi_gains))
    plan = plan_disturbance(scene, current_csv=args.current, reference_csv=args.reference_acc, seed=args.seed,
                            duration_s=args.duration)
    out = run_dir(args.out, name)
    with partial_on_stop(out / "results.json", "learning the disturbance"):
        dist = plan.realize()
    if dist.reference_text is not None:
        write_atomic(out / "reference_acc.csv", dist.reference_text)
    return model, dist, out


def peaks(run: Run) -> dict:
    """Peak of every contract signal of one run: ``hand_unit_x|y`` [m], ``foup_acc_x|y`` [m/s^2]."""
    out = {}
    for i, a in enumerate(run.axes):
        out[f"hand_unit_{a}"] = float(np.max(np.abs(run.hand_unit[:, i])))
        if run.foup_acc is not None:
            out[f"foup_acc_{a}"] = float(np.max(np.abs(run.foup_acc[:, i])))
        out[f"moving_mass_stroke_{a}"] = float(np.max(np.abs(run.moving_mass[:, i])))
    return out


def results(runs: dict[str, Run], main: str, *, extra: dict | None = None, partial: bool = False) -> dict:
    """``results.json`` per the contract for ``runs`` (must include ``open_loop``) and the main controller."""
    if "open_loop" not in runs or main not in runs:
        raise ValueError("results need an open_loop run and the main controller's run")
    per_run = {name: peaks(r) for name, r in runs.items()}
    metrics = {}
    for sig, v_open in per_run["open_loop"].items():
        if sig.startswith("moving_mass"):
            continue
        v = per_run[main][sig]
        metrics[sig] = {"open_loop_peak": v_open, "closed_loop_peak": v, "reduction": 1.0 - v / v_open}
    m = runs[main]
    for i, a in enumerate(m.axes):
        metrics[f"moving_mass_stroke_peak_{a}"] = float(np.max(np.abs(m.moving_mass[:, i])))
    metrics["end_stop_hits"] = m.end_stop_hits
    metrics["saturation_fraction"] = m.saturation_fraction
    return {"runs": per_run, "metrics": metrics, "main_controller": main, **(extra or {}), "partial": partial}


def actuator_momentum_ns(stroke_m: float, moving_mass_kg: float, force_n: float) -> float:
    """Eq 5.1: the most momentum the inertial actuator can give, ``sqrt(2 x m F)`` [N s] (full force over
    the full stroke)."""
    return float(np.sqrt(2.0 * stroke_m * moving_mass_kg * force_n))


def peak_momentum(t: np.ndarray, acc: np.ndarray, mass_kg: float) -> dict:
    """Momentum that cancelling the largest acceleration peak takes (section 5.2).

    The acceleration is integrated between the zero crossings around its largest absolute value: the
    velocity change of that peak, times the moving mass (hand unit + FOUP).
    """
    a = np.asarray(acc, dtype=float)
    k = int(np.argmax(np.abs(a)))
    sign = np.sign(a[k])
    lo = k
    while lo > 0 and np.sign(a[lo - 1]) == sign:
        lo -= 1
    hi = k
    while hi < len(a) - 1 and np.sign(a[hi + 1]) == sign:
        hi += 1
    dv = float(np.trapezoid(a[lo:hi + 1], t[lo:hi + 1]))
    return {"t_peak_s": float(t[k]), "acc_peak_mps2": float(a[k]), "delta_v_mps": dv,
            "momentum_ns": abs(dv) * mass_kg, "window_s": [float(t[lo]), float(t[hi])]}


def peak_ratios(t: np.ndarray, open_loop: np.ndarray, controlled: dict[str, np.ndarray],
                prominence: float = 0.15, window_s: float = 0.05) -> list[dict]:
    """Table 4.2: the open-loop displacement peaks and, per controller, the matching controlled peak.

    Open-loop peaks are the extrema (both signs) standing out by ``prominence`` of the largest; a
    controller's matching peak is its extremum of the same sign within ``window_s`` (the value at the same
    time if it has none). Ratio = controlled / open, as the thesis tabulates it.
    """
    from scipy import signal

    x = np.asarray(open_loop, dtype=float)
    prom = prominence * np.max(np.abs(x))
    idx = np.sort(np.concatenate([signal.find_peaks(x, prominence=prom)[0], signal.find_peaks(-x, prominence=prom)[0]]))
    half = int(round(window_s / (t[1] - t[0])))
    rows = []
    for i in idx:
        row = {"t_s": float(t[i]), "open_loop_m": float(x[i])}
        for name, y in controlled.items():
            seg = y[max(0, i - half):i + half + 1]
            v = float(seg.max() if x[i] > 0 else seg.min())
            row[f"{name}_m"] = v
            row[f"{name}_ratio"] = abs(v) / abs(x[i])
        rows.append(row)
    return rows


def dobc_scenario(argv, *, doc: str, scene: str, name: str, thesis: dict, x_only: bool = False,
                  q_rad_s: float = 80.0, method: str = "zoh") -> int:
    """Open loop vs DOBC on a FOUP scene (Figures 4-9, 4-11, 4-12): results.json, recording, figure, table.

    The main controller ``dobc`` is the twin-tuned DOBC (:mod:`twin.tuning`, Tustin); ``dobc_thesis`` is
    the thesis' recipe as printed (``q_rad_s``, ``method``, its gains), run on the same disturbance.
    ``x_only``: both stingers connected, only the X actuation VCA disturbs (Figure 4-11).
    """
    from twin.closed_loop import run
    from twin.io import save_figure, write_json
    from twin.recording import write_recording
    from twin.tuning import TWIN_TUNING, thesis_dobc, twin_dobc

    args = scenario_parser(doc).parse_args(argv)
    model, dist, out = start(args, scene, name, lambda m, g: {"dobc": twin_dobc(m, "x", gains=g)})
    current = dist.current_a.copy()
    if x_only:
        current[:, 1:] = 0.0
    info = {"scene": scene, "disturbance": dist.source, "x_only": x_only}
    runs = run_each({
        "open_loop": lambda: run(model, current, None, axes=dist.axes, pose_every=100),
        "dobc": lambda: run(model, current, twin_dobc(model, dist.axes, gains=args.pi_gains), axes=dist.axes,
                            pose_every=100),
        "dobc_thesis": lambda: run(model, current, thesis_dobc(model, dist.axes, q_rad_s, method), axes=dist.axes)}, out, info)
    res = results(runs, "dobc", extra={
        **info,
        "observer": {"method": "tustin", "q_rad_s": TWIN_TUNING.q_rad_s, "thesis_method": method,
                     "thesis_q_rad_s": q_rad_s},
        "tuning": asdict(TWIN_TUNING), "gains_si": None if args.pi_gains is None else asdict(args.pi_gains),
        "thesis_recipe_metrics": results(runs, "dobc_thesis")["metrics"],
        "thesis": thesis})
    write_recording(out / "recording.rrd", {k: runs[k] for k in ("open_loop", "dobc")}, title=name, model=model,
                    poses=runs["dobc"].extra["poses"])
    save_figure(_foup_figure({k: runs[k] for k in ("open_loop", "dobc")}, dist.axes), out / f"{name}.png")
    write_json(out / "results.json", res)
    print_reductions(res, thesis)
    print(f"wrote {out}")
    return 0


def print_reductions(res: dict, thesis: dict) -> None:
    """The summary table: open loop, twin DOBC, thesis recipe, beside the thesis' numbers."""
    th = res["thesis_recipe_metrics"]
    print(f"{'signal':<14} {'open loop':>11} {'DOBC':>11} {'reduction':>10} {'thesis recipe':>14}   thesis")
    for sig, m in res["metrics"].items():
        if isinstance(m, dict):
            scale, unit = (1e6, "um") if sig.startswith("hand_unit") else (1.0, "m/s^2")
            print(f"{sig:<14} {m['open_loop_peak'] * scale:>8.2f} {unit:<2} {m['closed_loop_peak'] * scale:>8.2f} "
                  f"{unit:<2} {100 * m['reduction']:>8.0f} % {100 * th[sig]['reduction']:>12.0f} %   "
                  f"{thesis.get(sig, '')}")
    m = res["metrics"]
    print(f"end-stop hits {m['end_stop_hits']} (thesis recipe {th['end_stop_hits']}), saturated "
          f"{100 * m['saturation_fraction']:.0f} % of samples (thesis recipe {100 * th['saturation_fraction']:.0f} %)")


def _foup_figure(runs: dict, axes: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, grid = plt.subplots(len(axes), 2, figsize=(11, 3.0 * len(axes)), squeeze=False)
    for i, a in enumerate(axes):
        for (name, r), style in zip(runs.items(), ("k-", "r-")):
            grid[i, 0].plot(r.t, r.hand_unit[:, i] * 1e6, style, lw=0.8, label=name.replace("_", " "))
            grid[i, 1].plot(r.t, r.foup_acc[:, i], style, lw=0.8, label=name.replace("_", " "))
        grid[i, 0].set_ylabel(f"x_HU,{a} [um]")
        grid[i, 1].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        for ax in grid[i]:
            ax.grid(True, alpha=0.3)
    grid[0, 0].legend(fontsize=8)
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout()
    return fig
