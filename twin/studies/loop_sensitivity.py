"""The controllers' linear loops on a scene (the shipped ones, and any of a shipped class built by a controller file
of one's own): what each does to the hand unit and the FOUP, per frequency.

In seconds rather than the minutes of a time-domain scan: every controller's linear law closed around the
scene's linearization (:class:`twin.loop_response.LoopModel`, friction off, the testbed's one-sample read delay)
on a fine grid. Per controller and axis (each axis driven alone on its actuation VCA): the closed/open ratio of
the hand unit and the FOUP, and the magnet stroke the loop spends per ampere; the loop's own sensitivity ``|det S|^(1/n)`` (the loop broken at
the coil currents), whose log Bode's integral balances, the integral itself beside what the open loop's unstable
poles make it; the closed loop's largest pole and least damped mode beside the plant's, and the ratios at that
mode itself, which the grid steps over when the loop leaves it nearly undamped. Reductions in one band
are paid for in another; this shows where, how much, and where a ratio above 1 is a notch of the open loop that
the loop fills (the open loop's own response is reported too).
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from twin.errors import InputError
from twin.io import pyplot, save_figure, write_results
from twin.learn_disturbance import AUTHORITY_BAND_HZ, SLOW_BAND_HZ
from twin.loop_response import LoopModel, below_cut_text, extremes, mode_peak
from twin.scenes import driven_axes, has_foup

NAME = "loop_sensitivity"
#: the ratio above which a loop is said to amplify (the robustness target)
BULGE = 1.3
#: bands shaded on the figure [Hz]: the record bands a FOUP scenario quotes, where the reference kinds put their
#: hand-unit displacement power (docs/reference_kinds.md, medians: broadband 84-95 % below 3 Hz, joint rings 94 %
#: at 5-15 Hz)
BANDS = {SLOW_BAND_HZ: "speed changes, broadband", AUTHORITY_BAND_HZ: "joint rings"}


@dataclass
class Result:
    """``results`` (results.json)."""

    results: dict


def study(model: mujoco.MjModel, scene: str, controllers: dict, f_hz: np.ndarray) -> Result:
    """Every controller of ``controllers`` (name -> controller built for ``model``) on ``f_hz`` [Hz]."""
    axes = driven_axes(model)
    f = np.asarray(f_hz, dtype=float)
    lm = LoopModel(model, axes)
    signals = ["hand_unit"] + (["foup_acc"] if has_foup(model) else [])
    out = {"scene": scene, "axes": axes, "f_hz": f.tolist(), "delay_samples": lm.delay, "bulge_ratio": BULGE,
           "plant_least_damped_mode": lm.least_damped_mode(), "open_loop": {}, "controllers": {}}
    per_a = {"hand_unit": "hand_unit_m_per_a", "foup_acc": "foup_acc_mps2_per_a"}
    for name, ctl in controllers.items():
        r = lm.response(ctl, f)
        if not out["open_loop"]:
            out["open_loop"] = {per_a[sig]: {a: np.abs(r.open[sig][:, j]).tolist() for j, a in enumerate(axes)}
                                for sig in signals}
        entry = {}
        # the magnet's stroke per ampere of disturbance: what the loop spends (the resting magnet's open-loop
        # stroke is no baseline to compare with)
        stroke = np.abs(r.closed["stroke"])
        entry["stroke_m_per_a"] = {a: {"closed_m_per_a": stroke[:, j].tolist(), "max_m_per_a": float(stroke[:, j].max()),
                                       "at_hz": float(f[int(np.argmax(stroke[:, j]))])} for j, a in enumerate(axes)}
        for sig in signals:
            ratio = r.ratio(sig)
            entry[sig] = {a: {"ratio": ratio[:, j].tolist(), **extremes(f, ratio[:, j])} for j, a in enumerate(axes)}
        sens = r.loop_sensitivity()
        entry["loop_sensitivity"] = {"ratio": sens.tolist(), **extremes(f, sens)}
        entry.update(lm.stability(ctl))
        entry["least_damped_peak"] = mode_peak(lm, ctl, entry["least_damped_mode"], signals)  # the grid steps over it
        out["controllers"][name] = entry
    return Result(out)


def frequency_grid(fmin_hz: float, fmax_hz: float, points: int, dt: float) -> np.ndarray:
    """``points`` frequencies geometric from ``fmin_hz`` to ``fmax_hz`` [Hz]; refuses a grid that is empty, not
    increasing or reaches the loop's Nyquist frequency ``0.5 / dt``."""
    if not (np.isfinite(fmin_hz) and np.isfinite(fmax_hz) and 0 < fmin_hz < fmax_hz):
        raise InputError(f"--fmin {fmin_hz} / --fmax {fmax_hz} Hz must be positive with fmin < fmax")
    if fmax_hz >= 0.5 / dt:
        raise InputError(f"--fmax {fmax_hz} Hz must be below the loop's Nyquist frequency {0.5 / dt:g} Hz")
    if not 2 <= points <= 20000:
        raise InputError(f"--points {points} must be in 2..20000")
    return np.geomspace(fmin_hz, fmax_hz, points)


def save(s: Result, out) -> None:
    """``results.json`` and ``loop_sensitivity.png`` into ``out``."""
    save_figure(figure(s), out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Per controller: each signal's largest ratio and deepest cut per axis, the loop sensitivity's peak, Bode's
    integral, stability and the least damped mode."""
    res = s.results
    p = res["plant_least_damped_mode"]
    print(f"{res['scene']}, linear loops (friction off, {len(res['f_hz'])} frequencies, each axis driven alone); "
          f"the plant's least damped mode {p['f_hz']:.2f} Hz, zeta {100 * p['zeta']:.3f} %")
    for name, e in res["controllers"].items():
        print(f"{name}:")
        for sig in ("hand_unit", "foup_acc"):
            if sig not in e:
                continue
            parts = [f"{a} max {v['max_ratio']:.2f}x at {v['at_hz']:.1f} Hz, {below_cut_text(v)}min "
                     f"{v['min_ratio']:.3f}x at {v['min_at_hz']:.1f} Hz" for a, v in e[sig].items()]
            print(f"  {sig.replace('_', ' '):<10} " + "; ".join(parts))
        parts = [f"{a} max {1e3 * v['max_m_per_a']:.2f} mm/A at {v['at_hz']:.1f} Hz" for a, v in e["stroke_m_per_a"].items()]
        print(f"  {'stroke':<10} " + "; ".join(parts))
        ls, m = e["loop_sensitivity"], e["least_damped_mode"]
        print(f"  loop sensitivity max {ls['max_ratio']:.2f}x at {ls['at_hz']:.1f} Hz; Bode integral "
              f"{e['bode_integral']:.4f} (open loop's unstable poles {e['unstable_log_sum']:.4f}); largest pole "
              f"|z| {e['max_abs_pole']:.9f}; least damped {m['f_hz']:.2f} Hz, zeta {100 * m['zeta']:.4f} %")
        pk = e["least_damped_peak"]
        parts = [f"{sig.replace('_', ' ')} {a} {v['ratio']:.2f}x" for sig, per in pk["signals"].items()
                 for a, v in per.items()]
        print(f"  at that mode, between the grid's points (steady state, built over {pk['build_up_s']:.3g} s): "
              + ", ".join(parts))


def figure(s: Result):
    """Per signal (hand unit, FOUP if any, loop sensitivity) the closed/open ratio against frequency for every
    controller (solid X, dashed Y), 1 and the 1.3x bulge marked; the FOUP panel also shows the open loop's own
    response (grey, right axis), whose notches the loops fill."""
    plt = pyplot()
    res = s.results
    f = np.asarray(res["f_hz"])
    panels = ["hand_unit"] + (["foup_acc"] if "foup_acc_mps2_per_a" in res["open_loop"] else []) + ["loop_sensitivity"]
    fig, axs = plt.subplots(len(panels), 1, figsize=(9, 3.0 * len(panels)), sharex=True)
    colors = {c: f"C{j}" for j, c in enumerate(res["controllers"])}
    for ax, sig in zip(axs, panels):
        for name, e in res["controllers"].items():
            if sig == "loop_sensitivity":
                ax.loglog(f, e[sig]["ratio"], color=colors[name], lw=1.2, label=name)
                continue
            for a, style in zip(res["axes"], ("-", "--")):
                ax.loglog(f, e[sig][a]["ratio"], style, color=colors[name], lw=1.2, label=f"{name} {a}")
        for (lo, hi), label in BANDS.items():
            lo, hi = max(lo, f[0]), min(hi, f[-1])
            if lo >= hi:  # the band lies outside the grid
                continue
            ax.axvspan(lo, hi, color="0.92", zorder=0)
            if sig == panels[0]:
                ax.text(np.sqrt(lo * hi), 0.02, label, transform=ax.get_xaxis_transform(), ha="center",
                        va="bottom", fontsize=7, color="0.35")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(res["bulge_ratio"], color="tab:red", lw=0.8, ls=":")
        ax.grid(True, which="both", alpha=0.3)
        title = {"hand_unit": "hand unit: closed / open", "foup_acc": "FOUP acceleration: closed / open",
                 "loop_sensitivity": "the loop's own sensitivity |det S|^(1/axes) (Bode's integral balances it)"}
        ax.set_ylabel("ratio")
        ax.set_title(title[sig], fontsize=9)
        if sig == "foup_acc":
            twin = ax.twinx()
            for a, style in zip(res["axes"], ("-", "--")):
                twin.loglog(f, res["open_loop"]["foup_acc_mps2_per_a"][a], style, color="0.6", lw=0.8)
            twin.set_ylabel("open loop [m/s^2 per A]", color="0.45", fontsize=8)
    axs[0].legend(fontsize=7, ncol=2)
    axs[-1].set_xlabel("frequency [Hz]")
    fig.suptitle(f"{res['scene']}: the controllers' linear loops (friction off; 1.3x dotted)", fontsize=10)
    fig.tight_layout()
    return fig
