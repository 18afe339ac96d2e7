"""Peaks, reductions and the thesis' derived figures (Table 4.2's peak ratios, eq 5.1's momentum).

A run's contract signals are ``hand_unit_<axis>`` [m], ``foup_acc_<axis>`` [m/s^2] and, beside them,
``moving_mass_stroke_<axis>`` [m]; a reduction is ``1 - closed / open`` of a peak (positive: the
controller helped). Consoles, figures and docs show it as the peak's change, ``-100 reduction`` [%] with its
sign (:func:`change_text`: ``-25 %`` smaller, ``+60 %`` larger). ``results.json`` follows the contract: ``runs.<run>.<signal>`` = peak,
``metrics.<signal>`` = open/closed peaks and reduction for the scenario's main controller.
"""
from __future__ import annotations

import numpy as np
from scipy import signal as sp_signal

STROKE_PREFIX = "moving_mass_stroke"


def peak_dict(axes: str, hand_unit, foup_acc, stroke) -> dict:
    """The contract's peaks from per-axis peak values (``foup_acc`` None: no FOUP)."""
    out = {}
    for i, a in enumerate(axes):
        out[f"hand_unit_{a}"] = float(hand_unit[i])
        if foup_acc is not None:
            out[f"foup_acc_{a}"] = float(foup_acc[i])
        out[f"{STROKE_PREFIX}_{a}"] = float(stroke[i])
    return out


def peaks(run, n: int | None = None) -> dict:
    """Peak of every contract signal of a :class:`twin.closed_loop.Run`, over its first ``n`` samples (all by
    default): ``hand_unit_x|y`` [m], ``foup_acc_x|y`` [m/s^2], ``moving_mass_stroke_x|y`` [m]."""
    rows = slice(None) if n is None else slice(0, n)
    top = lambda x: np.max(np.abs(x[rows]), axis=0)  # noqa: E731
    return peak_dict(run.axes, top(run.hand_unit), None if run.foup_acc is None else top(run.foup_acc),
                     top(run.moving_mass))


def reduction(open_peak, closed_peak):
    """``1 - closed / open`` (scalars or arrays): the share of a peak a controller took away."""
    return 1.0 - closed_peak / open_peak


#: a signal whose open-loop peak is below this share of the largest of its kind (hand unit, FOUP) is nearly still
#: open loop (the idle axis of an X-only record): a percentage of almost nothing reads as harm it is not
IDLE_SHARE = 0.01


def nearly_still(open_peaks: dict) -> list[str]:
    """The contract signals (strokes left out) of ``open_peaks`` (signal -> open-loop peak) that the open loop
    leaves nearly still: a peak below :data:`IDLE_SHARE` of the largest of its kind (hand unit, FOUP)."""
    sigs = {k: v for k, v in open_peaks.items() if not k.startswith(STROKE_PREFIX)}
    kind = {k: "hand_unit" if k.startswith("hand_unit") else "foup" for k in sigs}
    largest = {c: max(v for k, v in sigs.items() if kind[k] == c) for c in set(kind.values())}
    return [k for k, v in sigs.items() if v < IDLE_SHARE * largest[kind[k]]]


def worse_signals(metrics: dict) -> list[str]:
    """The signals whose peak the loop made larger, each with its change (in its unit where the open loop leaves
    it nearly still, :func:`nearly_still`: a percentage of almost nothing reads as harm it is not)."""
    signals = {sig: v for sig, v in metrics.items() if isinstance(v, dict)}
    still = nearly_still({sig: v["open_loop_peak"] for sig, v in signals.items()})
    worse = []
    for sig, v in signals.items():
        if not change_text(v["reduction"]).startswith("+"):
            continue
        if sig in still:
            scale, unit = (1e6, "um") if sig.startswith("hand_unit") else (1.0, "m/s^2")
            worse.append(f"{sig} {v['open_loop_peak'] * scale:.2g} -> {v['closed_loop_peak'] * scale:.2g} {unit} "
                         f"(nearly still open loop)")
        else:
            worse.append(f"{sig} {change_text(v['reduction'])}")
    return worse


def reductions(open_peaks: dict, closed_peaks: dict) -> dict:
    """Reduction of every contract signal (strokes left out) from two :func:`peaks` dicts."""
    return {k: reduction(v, closed_peaks[k]) for k, v in open_peaks.items() if not k.startswith(STROKE_PREFIX)}


def change_pct(reduction):
    """What a reader sees of a reduction: the peak's change vs open loop, ``-100 reduction = 100 (closed /
    open - 1)`` [%] (scalars or arrays; negative: the peak got smaller)."""
    return -100.0 * np.asarray(reduction, dtype=float) if np.ndim(reduction) else -100.0 * float(reduction)


def change_text(reduction, digits: int = 0) -> str:
    """A reduction (``1 - closed / open``) as the signed change a reader sees, with ``digits`` decimals.

    ``0.25`` -> ``"-25 %"`` (25 % smaller), ``-0.6`` -> ``"+60 %"`` (60 % larger); a change that rounds to
    zero reads ``"0 %"`` (no sign: neither smaller nor larger); None or NaN -> ``"n/a"``.
    """
    if reduction is None or not np.isfinite(reduction):
        return "n/a"
    text = f"{change_pct(reduction):+.{digits}f}"
    if float(text) == 0.0:
        text = text[1:]
    return f"{text} %"


def results(runs: dict, main: str, *, extra: dict | None = None, partial: bool = False) -> dict:
    """``results.json`` per the contract for ``runs`` (must include ``open_loop``) and the main controller."""
    if "open_loop" not in runs or main not in runs:
        raise ValueError("results need an open_loop run and the main controller's run")
    per_run = {name: peaks(r) for name, r in runs.items()}
    metrics = {}
    for sig, v_open in per_run["open_loop"].items():
        if sig.startswith(STROKE_PREFIX):
            continue
        v = per_run[main][sig]
        metrics[sig] = {"open_loop_peak": v_open, "closed_loop_peak": v, "reduction": reduction(v_open, v)}
    m = runs[main]
    for i, a in enumerate(m.axes):
        metrics[f"moving_mass_stroke_peak_{a}"] = float(np.max(np.abs(m.moving_mass[:, i])))
    metrics["end_stop_hits"] = m.end_stop_hits
    metrics["saturation_fraction"] = m.saturation_fraction
    clamp = foup_clamp(runs)
    return {"runs": per_run, "metrics": metrics, "main_controller": main, **({"foup_clamp": clamp} if clamp else {}),
            **(extra or {}), "partial": partial}


def foup_clamp(runs: dict) -> dict:
    """The FOUP clamp in every run (:class:`twin.closed_loop.Run`'s ``clamp_travel``): ``gap_m`` per axis with a
    clamp (the free travel to its ends [m]), ``travel_peak_m`` per run and axis (the largest travel from rest
    [m]) and ``impacts`` per run (how many times the FOUP reached the ends). Empty for a scene without a clamp."""
    # the axes whose clamp has ends (an unlimited slide has no gap to report impacts against)
    clamped = {name: p for name, r in runs.items() if (p := r.clamp_peaks())}
    if not clamped:
        return {}
    first = next(iter(clamped.values()))
    return {"gap_m": {a: m["clamp_gap_m"] for a, m in first.items()},
            "travel_peak_m": {name: {a: m["clamp_travel_peak_m"] for a, m in p.items()} for name, p in clamped.items()},
            "impacts": {name: runs[name].clamp_impacts for name in clamped}}


def clamp_text(clamp: dict, labels: dict[str, str]) -> str | None:
    """One console line of :func:`foup_clamp` for the runs named in ``labels`` (run -> what to call it), e.g.
    ``FOUP clamp travel (gap 748 um): open loop 826 / 446 um, 2 impacts; DOBC 602 / 310 um, 0 impacts``; None
    without a clamp."""
    if not clamp or not clamp["gap_m"]:
        return None
    gaps = [f"{1e6 * g:.0f}" for g in clamp["gap_m"].values()]  # in axis order, as the travels
    gap = gaps[0] if len(set(gaps)) == 1 else " / ".join(gaps)
    parts = [f"{label} {' / '.join(f'{1e6 * v:.0f}' for v in clamp['travel_peak_m'][run].values())} um, "
             f"{clamp['impacts'][run]} impact{'' if clamp['impacts'][run] == 1 else 's'}"
             for run, label in labels.items() if run in clamp["impacts"]]
    return f"FOUP clamp travel (gap {gap} um): {'; '.join(parts)}"


def momentum_capacity_ns(stroke_m: float, moving_mass_kg: float, force_n: float) -> float:
    """Eq 5.1: the most momentum an inertial actuator can give, ``sqrt(2 x m F)`` [N s] (full force over the
    full stroke ``x``)."""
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


def pulse_width_s(t: np.ndarray, acc: np.ndarray) -> float:
    """Width [s] of the largest acceleration peak as a half sine: ``pi dv / (2 A)`` with ``A`` the peak and ``dv``
    its velocity change (:func:`peak_momentum`), the way eq 5.1's 6.11 m/s^2 and 0.077 m/s make ~20 ms."""
    p = peak_momentum(t, acc, 1.0)
    return float(np.pi * abs(p["delta_v_mps"]) / (2.0 * abs(p["acc_peak_mps2"])))


def peak_ratios(t: np.ndarray, open_loop: np.ndarray, controlled: dict[str, np.ndarray],
                prominence: float = 0.15, window_s: float = 0.05) -> list[dict]:
    """Table 4.2: the open-loop displacement peaks and, per controller, the matching controlled peak.

    Open-loop peaks are the extrema (both signs) standing out by ``prominence`` of the largest; a
    controller's matching peak is its extremum of the same sign within ``window_s`` (the value at the same
    time if it has none). Ratio = controlled / open, as the thesis tabulates it.
    """
    x = np.asarray(open_loop, dtype=float)
    prom = prominence * np.max(np.abs(x))
    idx = np.sort(np.concatenate([sp_signal.find_peaks(x, prominence=prom)[0],
                                  sp_signal.find_peaks(-x, prominence=prom)[0]]))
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
