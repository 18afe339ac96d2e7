"""Every shipped controller on every family of inputs: where it helps, where it does harm, whether it hits.

Families (each judged apart, median and worst over its inputs):

- ``joint-rings`` and ``broadband``: the synthetic references of each kind (:data:`sysid.reference.KINDS`),
  seeds as given, learnt by ILC on the scene (read back from the disk cache when learnt before);
- ``records`` (only when given): a user's own measured records, conditioned and learnt as ``oht-twin ilc`` does;
- ``impacts``: played actuation-VCA currents, 10-40 ms half-sine pulses of 1-3 A from rest at random times
  plus 2-40 Hz noise (:func:`impact_currents`);
- ``slow``: adversarial slow forcing at the actuation VCAs' full current: a step, 0.5-3 Hz sines and a
  0.5-50 Hz chirp (:func:`slow_forcing`), where an inertial actuator of 11.2 mm stroke has no authority.

Per run: each contract signal's peak against the open loop on the same input (reduction ``1 - closed /
open``), end-stop hits, the stroke peak; per family and controller: the median and worst reduction per
signal, the worst harm (the largest ``closed / open - 1`` over signals and inputs), hits in all and the stroke
peak. Beside each open loop its floor (:class:`twin.open_loop_floor.OpenLoopFloor`): how far its peaks move
under white control-VCA currents of 1 mA, which no loop avoids; under slow forcing the FOUP knocks on its
clamp's ends and its peak is chaotic, so each controller's peaks are also judged against the largest nudged
open loop (``beyond_floor``, ``harm_beyond_floor``). A sensitivity scan (:func:`sensitivity`) plays small sines
across 0.5-50 Hz and reports the steady closed/open peak ratio of the hand unit and the FOUP per frequency:
feedback that reduces somewhere amplifies elsewhere (Bode's sensitivity integral), and the scan shows where.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy import signal

from sysid.progress import progress_bar
from twin.closed_loop import run
from twin.design.controller_set import Controllers
from twin.design.tuning import SHIPPED
from twin.errors import DivergenceError
from twin.io import pyplot, save_figure, write_results
from twin.loop_response import LoopModel, below_cut_text, extremes, mode_peak
from twin.metrics import change_pct, change_text, nearly_still, peaks, reductions
from twin.open_loop_floor import NUDGES, OpenLoopFloor
from twin.scenes import disturbance_range_a, driven_axes

NAME = "robustness_families"
#: the shipped controllers: name -> builder ``(model, axes) -> controller``
CONTROLLERS = SHIPPED
FAMILIES = ("joint-rings", "broadband", "impacts", "slow")
#: the family of a user's own records, judged beside the others when given
RECORDS = "records"
#: the slow sines [Hz] and the chirp's band [Hz]
SLOW_SINES_HZ = (0.5, 1.0, 2.0, 3.0)
CHIRP_HZ = (0.5, 50.0)
#: the sensitivity scan: frequencies [Hz], the actuation current's amplitude [A], periods played and how many of
#: the last ones are measured
SENSITIVITY_HZ = tuple(np.round(np.geomspace(0.5, 50.0, 16), 3))
SENSITIVITY_A = 0.3
SENSITIVITY_PERIODS, SENSITIVITY_MEASURED = 8, 3
#: the linear loop's grid [Hz]: fine enough for the FOUP's notches, which fall between the scan's frequencies
LINEAR_HZ = tuple(np.geomspace(0.5, 50.0, 400))
#: the goal on the broadband kind: median FOUP reduction in every axis, worst FOUP reduction, end-stop hits
GOAL = {"family": "broadband", "median_foup_reduction": 0.35, "worst_foup_reduction": 0.0, "end_stop_hits": 0}
#: do no harm: no signal's peak more than ``harm_bound`` above the open loop's on any input of a family, the slow
#: family's chirp left out (it shakes the hand unit harder than any coil can follow its magnet)
NO_HARM = {"harm_bound": 0.03, "left_out": ("chirp",)}


def on_axes(current_a: np.ndarray, current_axes: str, axes: str) -> np.ndarray:
    """A current (n, len(current_axes)) [A] on the scene's driven ``axes``: an axis the current does not drive
    (an X-only record on a two-axis scene) stays at zero."""
    out = np.zeros((len(current_a), len(axes)))
    for i, a in enumerate(current_axes):
        out[:, axes.index(a)] = current_a[:, i]
    return out


def full_current(model: mujoco.MjModel, axes: str) -> np.ndarray:
    """The actuation VCAs' current limit per axis [A]."""
    return disturbance_range_a(model, axes)[:, 1]


def slow_forcing(model: mujoco.MjModel, axes: str, duration_s: float = 3.0) -> dict[str, np.ndarray]:
    """The adversarial inputs at full current (Y a quarter period behind X): a step at 0.2 s, sines of
    :data:`SLOW_SINES_HZ` (ramped in over 0.2 s) and a logarithmic chirp over :data:`CHIRP_HZ` [A]."""
    dt = float(model.opt.timestep)
    t = np.arange(int(round(duration_s / dt))) * dt
    amp = full_current(model, axes)
    ramp = np.clip(t / 0.2, 0.0, 1.0)
    out = {"step": np.column_stack([np.where(t >= 0.2 + 0.3 * j, amp[j], 0.0) for j in range(len(axes))])}
    for f in SLOW_SINES_HZ:
        out[f"sine_{f:g}hz"] = np.column_stack([amp[j] * ramp * np.sin(2 * np.pi * f * t - j * np.pi / 2)
                                                for j in range(len(axes))])
    chirp = signal.chirp(t, CHIRP_HZ[0], t[-1], CHIRP_HZ[1], method="logarithmic", phi=-90.0) * ramp
    out["chirp"] = np.column_stack([amp[j] * chirp for j in range(len(axes))])
    return out


def impact_currents(seed: int, dt: float, axes: str, duration_s: float = 3.0) -> np.ndarray:
    """Played currents [A] (n, axes): 3-6 half-sine pulses per axis of 10-40 ms and 1-3 A at random times from
    rest, plus 2-40 Hz noise of 0.1 A peak."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s / dt))) * dt
    band = signal.butter(4, [2.0, 40.0], btype="bandpass", fs=1.0 / dt, output="sos")
    out = []
    for _ in axes:
        cur = np.zeros_like(t)
        for t0 in np.sort(rng.uniform(0.2, duration_s - 0.3, rng.integers(3, 7))):
            width = rng.uniform(0.010, 0.040)
            tau = t - t0
            cur += np.where((tau >= 0) & (tau < width), rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 3.0)
                            * np.sin(np.pi * np.clip(tau, 0, None) / width), 0.0)
        noise = signal.sosfilt(band, rng.standard_normal(len(t)))
        out.append(cur + 0.1 * noise / np.max(np.abs(noise)))
    return np.column_stack(out)


@dataclass
class Result:
    """``results`` (results.json) and the per-run rows it summarizes."""

    results: dict


def _judge(model, current: np.ndarray, axes: str, controllers: Controllers, floor: OpenLoopFloor | None = None) -> dict:
    """One input: open loop and every controller; per controller reductions, hits, stroke peak, harm, and the FOUP
    clamp's impacts (``clamp_impacts``: how many times it reached its ends, open loop and per controller). With a
    ``floor``: the open loop's floor (``open_loop_floor``: per signal ``floor`` and ``nudged_max``) and per
    controller each signal's change beyond it (``beyond_floor``: ``closed / max(open, nudged) - 1``) and the
    largest of them (``harm_beyond_floor``)."""
    opened = run(model, current, None, axes=axes)
    open_peaks = peaks(opened)
    still = nearly_still(open_peaks)  # left out of the harm: a percentage of almost nothing
    row = {"open_loop": open_peaks, "nearly_still_open_loop": still, "open_loop_clamp_impacts": opened.clamp_impacts,
           "controllers": {}}
    if floor is not None:
        row["open_loop_floor"] = floor.floor(open_peaks, current)
    for name in controllers.names():
        try:
            r = run(model, current, controllers.fresh(name), axes=axes)
        except DivergenceError as exc:
            row["controllers"][name] = {"diverged": str(exc)}
            continue
        closed = peaks(r)
        red = reductions(open_peaks, closed)
        row["controllers"][name] = entry = {"reductions": red, "end_stop_hits": int(r.end_stop_hits),
                                            "stroke_peak_m": float(np.max(np.abs(r.moving_mass))),
                                            "harm": float(max(-v for k, v in red.items() if k not in still)),
                                            "clamp_impacts": r.clamp_impacts,
                                            "saturation_fraction": float(r.saturation_fraction)}
        if floor is not None:
            top = row["open_loop_floor"]["nudged_max"]
            entry["beyond_floor"] = {s: float(closed[s] / max(open_peaks[s], top[s]) - 1.0) for s in top}
            entry["harm_beyond_floor"] = max(v for k, v in entry["beyond_floor"].items() if k not in still)
    return row


def summarize(rows: dict, controller: str) -> dict:
    """Over the inputs of one family (``rows``: input name -> :func:`_judge` row): per signal the median and
    worst reduction, the worst harm, hits in all, inputs with hits, the stroke peak [m], runs that diverged, the FOUP
    clamp's impacts in all and the inputs with any, for the controller and open loop
    (``open_loop_inputs_with_clamp_impacts``); with
    the open loop's floor, per signal the largest change beyond it (``worst_beyond_floor``) and the largest of
    those (``worst_harm_beyond_floor``)."""
    judged = [r for r in rows.values() if "reductions" in r["controllers"][controller]]
    ok = [r["controllers"][controller] for r in judged]
    out = {"inputs": len(rows), "diverged": len(rows) - len(ok)}
    stops = [r["controllers"][controller]["diverged"] for r in rows.values()
             if "diverged" in r["controllers"][controller]]
    if stops:  # why the first run that did not complete stopped
        out["first_stop"] = stops[0]
    if not ok:
        return out
    sigs = list(ok[0]["reductions"])

    def moved(s: str, key: str) -> list[float]:  # over the inputs whose open loop does not leave s nearly still
        return [r["controllers"][controller][key][s] for r in judged if s not in r.get("nearly_still_open_loop", ())]

    judged_reductions = {s: moved(s, "reductions") for s in sigs}
    out.update({"median_reduction": {s: float(np.median(v)) if v else None for s, v in judged_reductions.items()},
                "worst_reduction": {s: float(min(v)) if v else None for s, v in judged_reductions.items()},
                "worst_harm": float(max(e["harm"] for e in ok)),
                "end_stop_hits": int(sum(e["end_stop_hits"] for e in ok)),
                "inputs_with_hits": int(sum(e["end_stop_hits"] > 0 for e in ok)),
                "stroke_peak_m": float(max(e["stroke_peak_m"] for e in ok)),
                "clamp_impacts": int(sum(e["clamp_impacts"] for e in ok)),
                "inputs_with_clamp_impacts": int(sum(e["clamp_impacts"] > 0 for e in ok)),
                "open_loop_inputs_with_clamp_impacts": int(sum(r.get("open_loop_clamp_impacts", 0) > 0
                                                               for r in rows.values()))})
    if all("harm_beyond_floor" in e for e in ok):
        out["worst_beyond_floor"] = {s: float(max(v)) if (v := moved(s, "beyond_floor")) else None
                                     for s in ok[0]["beyond_floor"]}
        out["worst_harm_beyond_floor"] = float(max(e["harm_beyond_floor"] for e in ok))
    return out


def summarize_floor(rows: dict) -> dict:
    """The open loop's floor over the inputs of one family (``rows`` as :func:`summarize`'s): per signal the
    largest ``floor`` and the input it came from, and the largest ``floor_up``; empty without floors."""
    got = {name: r["open_loop_floor"] for name, r in rows.items() if "open_loop_floor" in r}
    if not got:
        return {}
    out = {}
    for sig in next(iter(got.values()))["floor"]:
        worst = max(got, key=lambda name: got[name]["floor"][sig])
        out[sig] = {"floor": float(got[worst]["floor"][sig]), "input": worst,
                    "floor_up": float(max(f["floor_up"][sig] for f in got.values()))}
    return out


def goal(summary: dict, axes: str) -> dict:
    """The broadband goal (:data:`GOAL`) per controller: met or not, with the numbers it rests on (not met where
    a run diverged or stopped)."""
    out = {}
    for name, s in summary.get(GOAL["family"], {}).items():
        if "median_reduction" not in s:
            out[name] = {"met": False, "why": "every run diverged or stopped"}
            continue
        med = {a: s["median_reduction"][f"foup_acc_{a}"] for a in axes}
        worst = {a: s["worst_reduction"][f"foup_acc_{a}"] for a in axes}
        met = (min(med.values()) >= GOAL["median_foup_reduction"] and min(worst.values()) >= GOAL["worst_foup_reduction"]
               and s["end_stop_hits"] <= GOAL["end_stop_hits"] and not s["diverged"])
        out[name] = {"met": bool(met), "median_foup_reduction": med, "worst_foup_reduction": worst,
                     "end_stop_hits": s["end_stop_hits"], "inputs_stopped": s["diverged"]}
    return out


def no_harm(families: dict) -> dict:
    """The no-harm bound (:data:`NO_HARM`) per controller and family (``families``: family -> input name ->
    :func:`_judge` row): the worst harm over the inputs judged, the input it came from, whether it is within the
    bound, and the same beyond the open loop's floor where that was measured. A run that diverged or stopped
    fails the bound (``inputs_stopped``: how many)."""
    out: dict = {}
    for family, rows in families.items():
        judged = {n: r for n, r in rows.items() if n not in NO_HARM["left_out"]}
        for name in next(iter(judged.values()))["controllers"] if judged else ():
            ok = {n: r["controllers"][name] for n, r in judged.items() if "harm" in r["controllers"][name]}
            if not ok:
                out.setdefault(name, {})[family] = {"met": False, "why": "every run diverged or stopped"}
                continue
            worst = max(ok, key=lambda n: ok[n]["harm"])
            lost = len(judged) - len(ok)
            entry = {"worst_harm": ok[worst]["harm"], "input": worst,
                     "met": bool(ok[worst]["harm"] <= NO_HARM["harm_bound"] and not lost), "inputs_stopped": lost}
            if all("harm_beyond_floor" in e for e in ok.values()):
                beyond = max(ok, key=lambda n: ok[n]["harm_beyond_floor"])
                entry.update(worst_harm_beyond_floor=ok[beyond]["harm_beyond_floor"], input_beyond_floor=beyond,
                             met_beyond_floor=bool(ok[beyond]["harm_beyond_floor"] <= NO_HARM["harm_bound"]
                                                   and not lost))
            out.setdefault(name, {})[family] = entry
    return out


def sensitivity(model, axes: str, controllers: Controllers, f_hz=SENSITIVITY_HZ, amplitude_a: float = SENSITIVITY_A,
                progress: bool = True) -> dict:
    """Small sines of ``amplitude_a`` [A] on every actuation VCA (Y a quarter period behind) at each of ``f_hz``:
    per controller and signal (hand unit, FOUP), worst over axes, over the steady tail (the last
    :data:`SENSITIVITY_MEASURED` of :data:`SENSITIVITY_PERIODS` periods):

    - ``ratio``: closed / open peak -- what a user sees, harmonics, quantization and governor events included;
    - ``harmonic_ratio``: closed / open amplitude at the driving frequency (a lock-in on the tail) -- the
      loop's linear transmissibility ratio (not its sensitivity ``S``, which :func:`linear_sensitivity` gives
      and Bode's integral constrains);

    and per measure the largest value and where it sits (``max_ratio``/``at_hz``, ``max_harmonic_ratio``/
    ``harmonic_at_hz``). A controller whose run diverges or stops is scanned no further: its entry is why
    (``stopped``) and at which frequency (``at_hz``)."""
    dt = float(model.opt.timestep)
    out = {"f_hz": [float(f) for f in f_hz], "amplitude_a": amplitude_a, "controllers": {}}
    ratios = {name: {"hand_unit": ([], []), "foup_acc": ([], [])} for name in controllers.names()}
    stopped = {}
    for f in progress_bar(f_hz, desc="sensitivity", unit="freq", enabled=progress):
        n = int(round(max(SENSITIVITY_PERIODS / f, 0.6) / dt))
        t = np.arange(n) * dt
        cur = np.column_stack([amplitude_a * np.clip(t * f, 0, 1) * np.sin(2 * np.pi * f * t - j * np.pi / 2)
                               for j in range(len(axes))])
        tail = slice(n - int(round(SENSITIVITY_MEASURED / f / dt)), n)
        lock_in = np.exp(-2j * np.pi * f * t[tail])
        ol = run(model, cur, None, axes=axes)
        for name in controllers.names():
            if name in stopped:
                continue
            try:
                r = run(model, cur, controllers.fresh(name), axes=axes)
            except DivergenceError as exc:  # a controller of your own that raised, or a loop that diverged
                stopped[name] = {"stopped": str(exc), "at_hz": float(f)}
                continue
            for sig, a, b in (("hand_unit", ol.hand_unit, r.hand_unit), ("foup_acc", ol.foup_acc, r.foup_acc)):
                if a is None:
                    continue
                peak, harmonic = ratios[name][sig]
                peak.append(float(np.max(np.max(np.abs(b[tail]), axis=0) / np.max(np.abs(a[tail]), axis=0))))
                harmonic.append(float(np.max(np.abs(lock_in @ b[tail]) / np.abs(lock_in @ a[tail]))))
    for name, per in ratios.items():
        if name in stopped:
            out["controllers"][name] = stopped[name]
            continue
        entry = {}
        for sig, (peak, harmonic) in per.items():
            if peak:
                k, h = int(np.argmax(peak)), int(np.argmax(harmonic))
                entry[sig] = {"ratio": peak, "max_ratio": peak[k], "at_hz": float(f_hz[k]),
                              "harmonic_ratio": harmonic, "max_harmonic_ratio": harmonic[h],
                              "harmonic_at_hz": float(f_hz[h])}
        out["controllers"][name] = entry
    return out


def linear_sensitivity(model, axes: str, controllers: Controllers, f_hz=LINEAR_HZ) -> dict:
    """The loops on the scene's linearization, friction off (:class:`twin.loop_response.LoopModel`), driven as
    the scan drives them (every axis, Y a quarter period behind): per controller and signal the closed/open
    ratio on ``f_hz`` (worst axis), its largest and smallest value and where; the loop's own sensitivity
    ``|det S| ** (1/axes)`` likewise (``loop_sensitivity``); Bode's integral of ``ln|det S|`` beside what the
    open loop's unstable poles make it; the least damped mode of the closed loop (the plant's is
    ``plant_least_damped_mode``)."""
    lm = LoopModel(model, axes)
    drive = np.exp(-0.5j * np.pi * np.arange(len(axes)))
    out = {"f_hz": [float(f) for f in f_hz], "plant_least_damped_mode": lm.least_damped_mode(), "controllers": {}}
    for name in controllers.names():
        ctl = controllers.fresh(name)
        try:
            r = lm.response(ctl, f_hz, drive=drive)
        except TypeError as exc:
            if name not in controllers.own:  # a shipped controller's law must be read: that is a bug
                raise
            out["controllers"][name] = {"no_linear_law": str(exc)}  # one of the user's, of another class
            continue
        entry = {sig: {**r.peak(sig), "ratio": r.worst_axis(sig).tolist()} for sig in ("hand_unit", "foup_acc")
                 if sig in r.open}
        sens = r.loop_sensitivity()
        entry["loop_sensitivity"] = {"ratio": sens.tolist(), **extremes(r.f_hz, sens)}
        entry.update(lm.stability(ctl))
        # the closed-loop yaw's peak, ~1e-5 Hz wide, falls between any grid's points
        entry["least_damped_peak"] = mode_peak(lm, ctl, entry["least_damped_mode"], drive=drive)
        out["controllers"][name] = entry
    return out


def study(model: mujoco.MjModel, scene: str, inputs: dict[str, dict[str, np.ndarray]], controllers: Controllers, *,
          out: Path | None = None, scan: bool = True, nudges: int = NUDGES, progress: bool = True) -> Result:
    """Every controller on every input of ``inputs`` (family -> input name -> current (n, axes) [A]); the
    open loop's floor from ``nudges`` nudged copies per input (:class:`twin.open_loop_floor.OpenLoopFloor`; 0
    skips it); the sensitivity scan if ``scan``. Partial results go to ``out / "results.json"`` after each
    input."""
    axes = driven_axes(model)
    floor = OpenLoopFloor(model, axes, nudges) if nudges else None
    res = {"scene": scene, "axes": axes, "controllers": controllers.names(), "families": {}, "summary": {},
           "goal_definition": GOAL, "no_harm_definition": {"harm_bound": NO_HARM["harm_bound"],
                                                           "left_out": list(NO_HARM["left_out"])},
           "partial": True}
    if floor is not None:
        res["open_loop_floor"] = {"nudges": floor.nudges, "nudge_rms_a": floor.rms_a, "families": {}}
    bar = progress_bar(total=sum(len(v) for v in inputs.values()), desc=NAME, unit="input", enabled=progress)
    try:
        for family, currents in inputs.items():
            rows = res["families"].setdefault(family, {})
            for name, cur in currents.items():
                rows[name] = _judge(model, cur, axes, controllers, floor)
                bar.update()
                if out is not None:
                    write_results(out / "results.json", res)
            res["summary"][family] = {c: summarize(rows, c) for c in controllers.names()}
            if floor is not None:
                res["open_loop_floor"]["families"][family] = summarize_floor(rows)
    finally:
        bar.close()
    res["goal"] = goal(res["summary"], axes)
    res["no_harm"] = no_harm(res["families"])
    if scan:
        res["sensitivity"] = sensitivity(model, axes, controllers, progress=progress)
        res["sensitivity"]["linear"] = linear_sensitivity(model, axes, controllers)
    res["partial"] = False
    return Result(res)


def save(s: Result, out: Path) -> None:
    """``results.json`` and ``robustness_families.png`` into ``out``."""
    save_figure(figure(s), out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Per family and controller: median / worst FOUP peak change per axis, worst harm (the largest change over
    the signals), with the floor the worst harm beyond it, hits, stroke peak, inputs on the FOUP clamp's ends
    (closed loop, open loop in brackets); changes vs open loop, negative:
    smaller. Then the open loop's floor per family and signal, the goal, the sensitivity scan and the linear
    loop."""
    res = s.results
    axes = res["axes"]
    floors = res.get("open_loop_floor")
    print(f"{'family':<12} {'controller':<12} " + " ".join(f"{'FOUP ' + a + ' med/worst':>17}" for a in axes)
          + f" {'worst harm':>10}" + (f" {'beyond floor':>12}" if floors else "")
          + f" {'hits':>5} {'stroke':>8} {'clamp':>7}  (peak changes vs open loop, negative: smaller; clamp: inputs "
            "on the FOUP clamp's ends, open loop's in brackets)")
    for family, per in res["summary"].items():
        for name, sm in per.items():
            if "median_reduction" not in sm:
                print(f"{family:<12} {name:<12} every run diverged or stopped; the first: "
                      f"{sm.get('first_stop', 'no input')}")
                continue
            foup = " ".join(f"{change_text(sm['median_reduction'].get(f'foup_acc_{a}')):>7} / "
                            f"{change_text(sm['worst_reduction'].get(f'foup_acc_{a}')):<7}" for a in axes)
            # the harm is already a change (closed / open - 1), i.e. minus a reduction
            beyond = f" {change_text(-sm['worst_harm_beyond_floor']):>12}" if "worst_harm_beyond_floor" in sm else ""
            clamp = (f"{sm['inputs_with_clamp_impacts']} ({sm['open_loop_inputs_with_clamp_impacts']})"
                     if "inputs_with_clamp_impacts" in sm else "-")
            harm = "none" if sm["worst_harm"] <= 0 else change_text(-sm["worst_harm"])  # every peak smaller
            print(f"{family:<12} {name:<12} {foup} {harm:>10}{beyond} "
                  f"{sm['end_stop_hits']:>5} {1e3 * sm['stroke_peak_m']:>6.2f}mm {clamp:>7}"
                  + (f"  ({sm['diverged']} of {sm['inputs']} runs diverged or stopped, left out; the first: "
                     f"{sm['first_stop']})" if sm["diverged"] else ""))
    if floors:
        print(f"open loop's floor ({floors['nudges']} nudges of {1e3 * floors['nudge_rms_a']:g} mA RMS on the control "
              "VCAs; the largest change of an open-loop peak they cause, either way, and upwards):")
        for family, per in floors["families"].items():
            print(f"  {family:<12} " + ", ".join(f"{sig} {100 * v['floor']:.2g} % ({v['input']}), up "
                                                f"{100 * v['floor_up']:.2g} %" for sig, v in per.items()))
    for name, g in res.get("goal", {}).items():
        print(f"goal on {GOAL['family']} (median FOUP change <= {change_text(GOAL['median_foup_reduction'])}, worst "
              f"<= {change_text(GOAL['worst_foup_reduction'])}, no hit), {name}: {'met' if g['met'] else 'not met'}")
    bound = res.get("no_harm_definition", NO_HARM)["harm_bound"]
    for name, per in res.get("no_harm", {}).items():
        parts = []
        for family, e in per.items():
            if "worst_harm" not in e:
                parts.append(f"{family} every run diverged or stopped")
                continue
            text = "met" if e["met"] else f"{change_text(-e['worst_harm'])} ({e['input']})"
            if e.get("inputs_stopped"):
                text += f", {e['inputs_stopped']} run{'s' if e['inputs_stopped'] > 1 else ''} diverged or stopped"
            if "worst_harm_beyond_floor" in e and not e["met"]:
                text += ", beyond the floor " + ("met" if e["met_beyond_floor"] else
                                                 change_text(-e["worst_harm_beyond_floor"]))
            parts.append(f"{family} {text}")
        print(f"no harm (no peak > {100 * bound:g} % above open loop; the chirp left out), {name}: " + "; ".join(parts))
    for name, e in res.get("sensitivity", {}).get("controllers", {}).items():
        if "stopped" in e:
            print(f"sensitivity {name}: stopped at {e['at_hz']:g} Hz: {e['stopped']}")
            continue
        parts = [f"{sig} peak max {v['max_ratio']:.2f}x at {v['at_hz']:g} Hz, first harmonic max "
                 f"{v['max_harmonic_ratio']:.2f}x at {v['harmonic_at_hz']:g} Hz" for sig, v in e.items()]
        print(f"sensitivity {name}: " + ", ".join(parts))
    lin = res.get("sensitivity", {}).get("linear")
    if lin:
        p = lin["plant_least_damped_mode"]
        print(f"linear loop (friction off, {len(lin['f_hz'])} frequencies, every axis driven at once as the scan "
              f"drives them, the worst axis; least damped plant mode {p['f_hz']:.2f} Hz, zeta "
              f"{100 * p['zeta']:.3f} %):")
        for name, e in lin["controllers"].items():
            if "no_linear_law" in e:
                print(f"  {name}: no linear law to analyse")
                continue
            parts = [f"{sig.replace('_', ' ')} max {v['max_ratio']:.2f}x at {v['at_hz']:.1f} Hz "
                     f"({below_cut_text(v)}min {v['min_ratio']:.2f}x at {v['min_at_hz']:.1f} Hz)"
                     for sig, v in e.items() if isinstance(v, dict) and "max_ratio" in v]
            m = e["least_damped_mode"]
            at_mode = ", ".join(f"{sig.replace('_', ' ')} {max(v['ratio'] for v in per.values()):.2f}x"
                                for sig, per in e["least_damped_peak"]["signals"].items())
            print(f"  {name}: " + ", ".join(parts) + f"; Bode integral {e['bode_integral']:.4f} (open loop's unstable "
                  f"poles {e['unstable_log_sum']:.4f}); least damped {m['f_hz']:.2f} Hz, zeta {100 * m['zeta']:.3f} %"
                  f", there between the grid's points {at_mode}")


def figure(s: Result):
    """Per family: each controller's median (bar) and worst (dot) FOUP peak change per axis, the worst beyond the
    open loop's floor (hollow) where it was measured, hits written under;
    and the sensitivity scan (closed/open peak, and closed/open at the drive frequency, vs frequency)."""
    plt = pyplot()
    res = s.results
    fams = list(res["summary"])
    scan = "sensitivity" in res
    n = len(fams)
    fig = plt.figure(figsize=(max(4.0 * n, 12.0 if scan else 4.0), 8.0 if scan else 4.0))  # room for the scan
    grid = fig.add_gridspec(2 if scan else 1, 2 * n)
    # a row of families, and under it the two sensitivity measures side by side
    family_axes = [fig.add_subplot(grid[0, 2 * j:2 * j + 2]) for j in range(n)]
    scan_axes = [fig.add_subplot(grid[1, :n]), fig.add_subplot(grid[1, n:])] if scan else []
    ctls = res["controllers"]
    width = 0.8 / max(1, len(res["axes"]))
    for ax, family in zip(family_axes, fams):
        shown = [np.nan]  # every median and worst drawn [%]
        for j, a in enumerate(res["axes"]):
            x = np.arange(len(ctls)) + (j - (len(res["axes"]) - 1) / 2) * width
            med = change_pct([res["summary"][family][c].get("median_reduction", {}).get(f"foup_acc_{a}", np.nan) for c in ctls])
            worst = change_pct([res["summary"][family][c].get("worst_reduction", {}).get(f"foup_acc_{a}", np.nan) for c in ctls])
            shown += [*med, *worst]
            ax.bar(x, med, width, label=f"FOUP {a} median")
            ax.plot(x, worst, "kv", ms=5, label="worst" if j == 0 else None)
            beyond = 100 * np.array([res["summary"][family][c].get("worst_beyond_floor", {}).get(f"foup_acc_{a}")
                                     for c in ctls], dtype=float)  # None (nearly still on every input): NaN
            if np.isfinite(beyond).any():  # against the largest nudged open loop of each input
                ax.plot(x, beyond, "v", color="tab:red", mfc="none", ms=6,
                        label="worst beyond the open loop's floor" if j == 0 else None)
        hits = [res["summary"][family][c].get("end_stop_hits", 0) for c in ctls]
        lost = ["median_reduction" not in res["summary"][family][c] for c in ctls]  # every run diverged or stopped
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(np.arange(len(ctls)), [f"{c}\n{'diverged' if d else f'{h} hits'}"
                                             for c, h, d in zip(ctls, hits, lost)], fontsize=7,
                      rotation=30 if max(map(len, ctls)) * len(ctls) > 48 else 0)  # long names would overlap
        for label, h, d in zip(ax.get_xticklabels(), hits, lost):
            label.set_color("tab:red" if h or d else "0.2")
        top = np.nanmax(np.abs(shown), initial=0.0)
        wide = top > 300  # one large harm would flatten every other bar
        if wide:
            ax.set_yscale("symlog", linthresh=100)  # linear within +-100 %, logarithmic beyond
            ax.set_ylim(top=3.0 * top)  # room above the largest marker
            ax.set_yticks([-100, -50, 0, 50, 100, *(10.0 ** np.arange(3, np.ceil(np.log10(3.0 * top))))])
            ax.yaxis.set_major_formatter("{x:g}")  # plain percent, not powers of ten
        given = list(res["families"][family])
        ax.set_title(f"{family}: {', '.join(given)}" if family == RECORDS and len(given) <= 3 else
                     f"{family} ({len(given)} inputs)", fontsize=9)  # a user's records by name
        ax.set_ylabel("FOUP peak change vs open loop [%]\n(negative: smaller" + ("; linear within +-100 %)" if wide
                                                                              else ")"))
        ax.grid(True, axis="y", alpha=0.3)
    # in the figure's corner: inside a panel it covers the bars of the first controllers
    fig.legend(*family_axes[0].get_legend_handles_labels(), loc="upper left", fontsize=7, ncol=4, frameon=False)
    if scan:
        sens = res["sensitivity"]
        lin = sens.get("linear")
        colors = {c: f"C{j}" for j, c in enumerate(sens["controllers"])}
        for ax, key, title in ((scan_axes[0], "ratio", "closed / open steady peak"),
                               (scan_axes[1], "harmonic_ratio", "closed / open at the drive frequency")):
            for c, e in sens["controllers"].items():
                for sig, style in (("hand_unit", "o-"), ("foup_acc", "s--")):
                    if sig not in e:
                        continue
                    if key == "harmonic_ratio" and lin and sig in lin["controllers"][c]:  # markers over the
                        # linear loop's fine grid (a controller of the user's own may have no linear law)
                        ax.loglog(sens["f_hz"], e[sig][key], style[0], color=colors[c], ms=3.5, mfc="none")
                        ax.loglog(lin["f_hz"], lin["controllers"][c][sig]["ratio"], style[1:], color=colors[c],
                                  lw=1.0, label=f"{c} {sig.replace('_acc', '')}")
                    elif key == "harmonic_ratio" and lin:  # no linear law to draw: the scan's markers alone
                        ax.loglog(sens["f_hz"], e[sig][key], style[0], color=colors[c], ms=3.5,
                                  label=f"{c} {sig.replace('_acc', '')} (scan only)")
                    else:
                        ax.loglog(sens["f_hz"], e[sig][key], style[1:], color=colors[c], marker=style[0], ms=3,
                                  label=f"{c} {sig.replace('_acc', '')}")
            ax.axhline(1.0, color="k", lw=0.8)
            ax.axhline(1.3, color="tab:red", lw=0.8, ls=":")
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(title, fontsize=9)
            ax.set_title(f"sensitivity, {sens['amplitude_a']:g} A sines" + (
                "\nmarkers: the scan (friction on), lines: the linear loop (friction off)"
                if key == "harmonic_ratio" and lin else ""), fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        for ax in scan_axes:
            for c, e in sens["controllers"].items():
                if "stopped" in e:  # nothing to draw: say so in the legend
                    ax.plot([], [], " ", label=f"{c}: stopped at {e['at_hz']:g} Hz")
            ax.legend(fontsize=7, ncol=2)
    fig.suptitle(f"{res['scene']}: every controller on every family", fontsize=10)
    fig.tight_layout()
    return fig
