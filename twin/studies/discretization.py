"""Future work 7: the disturbance observer sampled by Tustin, ZOH or pole-zero matching, and what it does.

The thesis samples eq 4.1 by Tustin (eq 4.3) and eq 4.7 by ZOH (eq 4.8) and suggests (section 5.3, item 7)
that ZOH "may not be the most appropriate". This module measures, for each observer and method:

- coefficient conditioning: how far the second-order sections and the direct form ``b``, ``a`` are from
  the exact discretization, evaluated where it is well conditioned (Tustin: the continuous response at the
  warped frequency, an identity; ZOH: the sampled state space of a chain of sections; matched: the mapped
  poles and zeros in product form), and how far the previous ZOH sections (zeros by rooting ``b``) were;
- the discretization error against the continuous observer and the phase it adds at Table 4.1's
  frequencies (the observed disturbance lags the actual one by Q's lag plus this);
- the closed loop: the lumped linear model's closed-loop poles per method and sample period (the least
  damped oscillatory pole), and the twin's peaks with the twin DOBC sampled each way.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import mujoco
import numpy as np
from scipy import signal

from controllers.constants import (
    CONTROL_FORCE_CONSTANT_N_PER_A,
    OBSERVER_Q_FOUP_RAD_S,
    OBSERVER_Q_HAND_UNIT_RAD_S,
    TABLE_4_1,
)
from controllers.discrete import SOSBank
from controllers.lumped_model import lumped_ss
from controllers.observer import METHODS, discretize, observer_q, section_chain, sections
from controllers.stability import UNSTABLE_MARGIN, closed_loop_poles
from controllers.thesis_models import THESIS_TFS
from twin.closed_loop import Run, run
from twin.design.tuning import twin_dobc, twin_observer
from twin.disturbance import Disturbance
from twin.io import pyplot, run_each, save_figure, write_results
from twin.metrics import change_pct, change_text, results
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model

#: Table 4.1's frequencies [rad/s] (theoretical lag of 1/(s+150)^2: 126.3 deg, 141.7 deg)
TABLE_4_1_RAD_S = tuple(w for w, _, _ in TABLE_4_1)
#: the variants compared: the three methods and the previous ZOH sections (zeros rooted from ``b``)
VARIANTS = METHODS + ("zoh_rooted",)
#: sample periods of the lumped-model stability table [s] (10 kHz down to 250 Hz; the DOBC's 100 Hz
#: velocity filter needs Nyquist above it)
STABILITY_DT_S = (1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 4e-3)
#: the slower loop the observers are also compared at [s] (1 kHz)
SLOW_DT_S = 1e-3
#: the scenes whose twin observers and lumped loops are compared
SCENES = ("hand_unit_x", "foup_x", "foup_xy")
#: the observers the Bode figures show
SHOWN = ("eq_4.1", "eq_4.7", "twin_foup_x", "twin_foup_xy")


@dataclass(frozen=True)
class ObserverCase:
    """One disturbance observer: continuous DO [output per m] and its low-pass Q, where it comes from."""

    name: str
    description: str
    observer: control.TransferFunction
    q: control.TransferFunction


def observer_cases(models: dict) -> list[ObserverCase]:
    """The thesis' eqs 4.1 (Q corner 150 rad/s) and 4.7 (80 rad/s), Gain = 1, and the twin DOBC's observer
    on each scene of ``models`` (scene name -> MjModel)."""
    thesis = (("4.1", OBSERVER_Q_HAND_UNIT_RAD_S), ("4.7", OBSERVER_Q_FOUP_RAD_S))
    cases = [ObserverCase(f"eq_{eq}", f"thesis eq {eq} ({THESIS_TFS[eq].description})", THESIS_TFS[eq].tf,
                          observer_q(THESIS_TFS[eq].tf, q)) for eq, q in thesis]
    for scene, model in models.items():
        do, q = twin_observer(model)
        cases.append(ObserverCase(f"twin_{scene}", f"twin DOBC observer on {scene} (lumped X1/F inverted)", do, q))
    return cases


def rooted_zoh(tf: control.TransferFunction, dt: float) -> np.ndarray:
    """The ZOH sections as ``discretize`` built them before: exact poles, zeros by rooting the sampled
    numerator ``b``, DC gain matched. Kept only to measure what that did."""
    d = discretize(tf, dt, "zoh")
    z = np.roots(np.trim_zeros(d.b, "f"))
    p = np.exp(np.roots(np.atleast_1d(np.squeeze(tf.den[0][0]))) * dt)
    k = float(np.real(complex(control.dcgain(tf)) * np.prod(1 - p) / np.prod(1 - z)))
    return sections(z, p, k)


def variant_sos(tf: control.TransferFunction, dt: float, variant: str) -> np.ndarray:
    return rooted_zoh(tf, dt) if variant == "zoh_rooted" else discretize(tf, dt, variant).sos


def exact_response(tf: control.TransferFunction, dt: float, method: str, w_rad_s: np.ndarray) -> np.ndarray:
    """The exact discretization's response at ``w_rad_s`` [rad/s], evaluated without a polynomial in z.

    Tustin: ``H(e^{jwT}) = H_c(j (2/T) tan(wT/2))`` (the bilinear map is a frequency warp). ZOH: the
    ZOH-sampled :func:`controllers.observer.section_chain`, ``C (zI - A)^-1 B + D``. Matched: gain, mapped
    poles and zeros in product form.
    """
    z = np.exp(1j * w_rad_s * dt)
    if method == "tustin":
        return tf(1j * 2.0 / dt * np.tan(w_rad_s * dt / 2))
    if method == "zoh":
        sysd = control.sample_system(section_chain(tf), dt, method="zoh")
        A, B, C, D = (np.asarray(m, dtype=float) for m in (sysd.A, sysd.B, sysd.C, sysd.D))
        n = A.shape[0]
        return np.array([(C @ np.linalg.solve(zk * np.eye(n) - A, B) + D)[0, 0] for zk in z])
    num, den = np.atleast_1d(np.squeeze(tf.num[0][0])), np.atleast_1d(np.squeeze(tf.den[0][0]))
    zd = np.concatenate([np.exp(np.roots(num) * dt), -np.ones(len(den) - len(num))])
    pd = np.exp(np.roots(den) * dt)
    k = complex(control.dcgain(tf)) * np.prod(1 - pd) / np.prod(1 - zd)
    return k * np.prod(z[:, None] - zd[None, :], axis=1) / np.prod(z[:, None] - pd[None, :], axis=1)


def _rel(h: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(h / ref - 1.0)))


def observer_metrics(case: ObserverCase, dt: float, f_max_hz: float = 1000.0, n: int = 400) -> dict:
    """Per variant: conditioning, error against the continuous DO up to ``f_max_hz`` (at most 0.4 of the
    sample rate), and the lag the discretization adds at Table 4.1's frequencies.

    Keys per variant: ``sos_vs_exact``, ``direct_form_vs_exact`` (max relative error of the sections and of
    ``b``, ``a`` against :func:`exact_response` of the method), ``vs_continuous`` (max relative error of the
    sections against the continuous DO), ``q_vs_continuous`` (the same for Q), ``added_lag_deg`` and
    ``observed_lag_deg`` at :data:`TABLE_4_1_RAD_S` (``-angle(DO_d / DO_c)``, and with Q's own lag: the
    lag of the observed disturbance behind the actual one on a perfect nominal model).
    """
    f_top = min(f_max_hz, 0.4 / dt)
    w = 2 * np.pi * np.geomspace(0.1, f_top, n)
    wt = np.asarray(TABLE_4_1_RAD_S)
    hc, qc, hc_t = case.observer(1j * w), case.q(1j * w), case.observer(1j * wt)
    out = {"f_max_hz": f_top}
    for variant in VARIANTS:
        method = "zoh" if variant == "zoh_rooted" else variant
        sos = variant_sos(case.observer, dt, variant)
        _, h = signal.sosfreqz(sos, worN=w * dt)
        _, h_t = signal.sosfreqz(sos, worN=wt * dt)
        _, hq = signal.sosfreqz(variant_sos(case.q, dt, variant), worN=w * dt)
        _, hq_t = signal.sosfreqz(variant_sos(case.q, dt, variant), worN=wt * dt)
        exact = exact_response(case.observer, dt, method, w)
        row = {"sos_vs_exact": _rel(h, exact), "vs_continuous": _rel(h, hc), "q_vs_continuous": _rel(hq, qc),
               "added_lag_deg": (-np.degrees(np.angle(h_t / hc_t))).tolist(),
               "observed_lag_deg": (-np.degrees(np.angle(case.q(1j * wt) * h_t / hc_t))).tolist(),
               "q_added_lag_deg": (-np.degrees(np.angle(hq_t / case.q(1j * wt)))).tolist()}
        if variant != "zoh_rooted":
            d = discretize(case.observer, dt, variant)
            with np.errstate(all="ignore"):
                _, hb = signal.freqz(d.b, d.a, worN=w * dt)
            row["direct_form_vs_exact"] = _rel(hb, exact)
        out[variant] = row
    return out


def least_damped(poles: np.ndarray, dt: float) -> dict:
    """Largest |z| and the least damped oscillatory pole (above 0.05 Hz) of a discrete pole set:
    ``s = ln z / T``, damping ratio ``-Re s / |s|`` (negative: growing)."""
    s = np.log(poles.astype(complex)) / dt
    hz = np.abs(s.imag) / (2 * np.pi)
    zeta = np.where(hz > 0.05, -s.real / np.maximum(np.abs(s), 1e-300), np.inf)
    i = int(np.argmin(zeta))
    return {"max_abs_pole": float(np.max(np.abs(poles))), "min_zeta": float(zeta[i]), "min_zeta_hz": float(hz[i])}


def twin_dobc_variant(model, axes: str, variant: str, dt: float | None = None):
    """The twin DOBC (:func:`twin.design.tuning.twin_dobc`) with its observer and Q sampled by ``variant``."""
    if variant != "zoh_rooted":
        return twin_dobc(model, axes, variant, dt=dt)
    ctl = twin_dobc(model, axes, "zoh", dt=dt)
    do, q = twin_observer(model)
    ctl.observer, ctl.q = SOSBank(rooted_zoh(do, ctl.dt)), SOSBank(rooted_zoh(q, ctl.dt))
    return ctl


def stability_table(model, dts=STABILITY_DT_S, variants=VARIANTS) -> dict:
    """Closed-loop poles of the twin DOBC (X) on the scene's lumped model per variant and sample period:
    ``{variant: [{dt_s, stable, max_abs_pole, min_zeta, min_zeta_hz}, ...]}`` (the plant ZOH-sampled at
    the same period, :mod:`controllers.stability`)."""
    plant = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[[0, 1], [1]]  # F_ctrl -> x_hu, stroke
    out = {}
    for variant in variants:
        rows = []
        for dt in dts:
            poles = closed_loop_poles(plant, twin_dobc_variant(model, "x", variant, dt=dt),
                                      CONTROL_FORCE_CONSTANT_N_PER_A)
            info = least_damped(poles, dt)
            rows.append({"dt_s": float(dt), "stable": bool(info["max_abs_pole"] <= 1 + UNSTABLE_MARGIN), **info})
        out[variant] = rows
    return out


@dataclass
class Result:
    """The twin runs (``open_loop`` and ``dobc_<variant>``), the observers compared, the loop's step [s] and
    ``results.json``'s content (``methods``: each variant's metrics; ``observers``: :func:`observer_metrics`
    per sample rate; ``stability``: :func:`stability_table` per scene)."""

    runs: dict[str, Run]
    cases: list[ObserverCase]
    dt: float
    results: dict


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, scene: str) -> Result:
    """The twin DOBC sampled by each of :data:`VARIANTS` on ``dist`` (``model`` is ``scene``), then the
    observers' metrics at the scene's step and at :data:`SLOW_DT_S` and the lumped loops' stability on each
    of :data:`SCENES`. Partial results go to ``out / "results.json"`` if a run is stopped."""
    dt = float(model.opt.timestep)
    info = {"scene": scene, "disturbance": dist.source, "main_method": "tustin"}
    makers = {"open_loop": lambda: run(model, dist.current_a, None, axes=dist.axes)}
    for v in VARIANTS:
        makers[f"dobc_{v}"] = (lambda v=v: run(model, dist.current_a, twin_dobc_variant(model, dist.axes, v),
                                               axes=dist.axes))
    runs = run_each(makers, out, info)
    methods = {name: results(runs, name)["metrics"] for name in runs if name != "open_loop"}
    models = {s: load_model(s) for s in SCENES}
    cases = observer_cases(models)
    observers = {f"{1 / T:g} Hz": {c.name: observer_metrics(c, T) for c in cases} for T in (dt, SLOW_DT_S)}
    stability = {s: stability_table(m) for s, m in models.items()}
    res = results(runs, "dobc_tustin", extra={
        **info, "methods": methods, "observers": observers, "stability": stability,
        "table_4_1_rad_s": list(TABLE_4_1_RAD_S),
        "observer_cases": {c.name: c.description for c in cases}})
    return Result(runs, cases, dt, res)


def save(result: Result, out: Path) -> None:
    """The Bode figures at the loop's rate and at 1 kHz, the peaks and stability figures, and
    ``results.json``, into ``out``."""
    res, dt = result.results, result.dt
    show = [c for c in result.cases if c.name in SHOWN]
    save_figure(bode_figure(show, dt), out / "discretization_bode.png")
    save_figure(bode_figure(show, SLOW_DT_S), out / "discretization_bode_1khz.png")
    save_figure(peaks_figure(res["methods"], res["runs"]["open_loop"]), out / "discretization_peaks.png")
    save_figure(stability_figure(res["stability"]), out / "discretization_stability.png")
    write_results(out / "results.json", res)


def print_summary(result: Result) -> None:
    """:func:`print_tables` of the results."""
    print_tables(result.results)


def bode_figure(cases: list[ObserverCase], dt: float):
    """Magnitude, phase and relative error against the continuous DO, per observer and variant."""
    plt = pyplot()

    f = np.geomspace(0.1, 0.45 / dt, 500)
    w = 2 * np.pi * f
    styles = {"tustin": ("tab:blue", "-"), "zoh": ("tab:red", "--"), "matched": ("tab:green", ":"),
              "zoh_rooted": ("tab:gray", "-.")}
    fig, grid = plt.subplots(3, len(cases), figsize=(4.2 * len(cases), 8.5), sharex=True, squeeze=False)
    for j, case in enumerate(cases):
        hc = case.observer(1j * w)
        grid[0, j].semilogx(f, 20 * np.log10(np.abs(hc)), "k-", lw=2.2, alpha=0.5, label="continuous")
        grid[1, j].semilogx(f, np.degrees(np.unwrap(np.angle(hc))), "k-", lw=2.2, alpha=0.5)
        for variant, (color, ls) in styles.items():
            _, h = signal.sosfreqz(variant_sos(case.observer, dt, variant), worN=w * dt)
            label = variant.replace("zoh_rooted", "ZOH, zeros rooted (before)")
            grid[0, j].semilogx(f, 20 * np.log10(np.abs(h)), color=color, ls=ls, lw=1, label=label)
            grid[1, j].semilogx(f, np.degrees(np.unwrap(np.angle(h))), color=color, ls=ls, lw=1)
            grid[2, j].loglog(f, np.abs(h / hc - 1), color=color, ls=ls, lw=1)
        scale = "dB re 1 N/m" if case.name.startswith("twin_") else "dB at the thesis' gain 1"
        grid[0, j].set_title(f"{case.name.replace('_', ' ')} ({scale})", fontsize=9)
        for ax in grid[:, j]:
            ax.grid(True, which="both", alpha=0.3)
        grid[2, j].set_xlabel("frequency [Hz]")
    grid[0, 0].set_ylabel("|DO| [dB, as titled]")
    grid[1, 0].set_ylabel("phase [deg]")
    grid[2, 0].set_ylabel("|DO_d / DO_c - 1|")
    grid[0, 0].legend(fontsize=7)
    fig.suptitle(f"disturbance observers sampled at {1 / dt:g} Hz", fontsize=10)
    fig.tight_layout()
    return fig


def peaks_figure(methods: dict, open_loop: dict):
    """Closed-loop peak change vs open loop [%] per signal for each variant (hatched: an end-stop hit)."""
    plt = pyplot()

    signals = [s for s in open_loop if not s.startswith("moving_mass")]
    fig, ax = plt.subplots(figsize=(8, 3.8))
    width = 0.8 / len(methods)
    for i, (name, m) in enumerate(methods.items()):
        change = [change_pct(m[s]["reduction"]) for s in signals]
        x = np.arange(len(signals)) + (i - (len(methods) - 1) / 2) * width
        bars = ax.bar(x, change, width, label=f"{name} ({m['end_stop_hits']} end-stop hits)")
        if m["end_stop_hits"]:
            for b in bars:
                b.set_hatch("//")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(signals)), [s.replace("_", " ") for s in signals])
    ax.set_ylabel("peak change vs open loop [%]\n(negative: smaller)")
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def stability_figure(stability: dict):
    """Least damped closed-loop pole of the lumped loop vs sample rate, per scene and variant."""
    plt = pyplot()

    styles = {"tustin": ("tab:blue", "o-"), "zoh": ("tab:red", "s--"), "matched": ("tab:green", "^:"),
              "zoh_rooted": ("tab:gray", "x-.")}
    fig, axes = plt.subplots(1, len(stability), figsize=(4.2 * len(stability), 3.6), squeeze=False)
    for ax, (scene, table) in zip(axes[0], stability.items()):
        for v, rows in table.items():
            color, fmt = styles[v]
            ax.semilogx([1 / r["dt_s"] for r in rows], [r["min_zeta"] for r in rows], fmt, color=color, ms=4,
                        label=v)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_title(f"{scene} (lumped, X)", fontsize=9)
        ax.set_xlabel("loop rate [Hz]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("least damping ratio of the closed loop")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def print_tables(res: dict) -> None:
    """Conditioning and lag at the scene's rate, closed-loop peaks, lumped stability at the slowest rates."""
    for key, cases in res["observers"].items():
        print(f"observers at {key}: max relative error up to {next(iter(cases.values()))['f_max_hz']:g} Hz, "
              f"lag added at {TABLE_4_1_RAD_S[0]} rad/s (DO / Q)")
        print(f"{'observer':<18} {'variant':<11} {'SOS vs exact':>12} {'b,a vs exact':>12} {'vs continuous':>13} "
              f"{'lag DO, Q [deg]':>16}")
        for name, m in cases.items():
            for v in VARIANTS:
                r = m[v]
                ba = r.get("direct_form_vs_exact")
                print(f"{name:<18} {v:<11} {r['sos_vs_exact']:>12.2e} {'-' if ba is None else f'{ba:.2e}':>12} "
                      f"{r['vs_continuous']:>13.2e} {r['added_lag_deg'][0]:>7.2f} {r['q_added_lag_deg'][0]:>7.2f}")
    print(f"twin closed loop on {res['scene']} (peak change vs open loop, negative: smaller; end-stop hits)")
    for name, m in res["methods"].items():
        sig = "  ".join(f"{s} {change_text(v['reduction'])}" for s, v in m.items() if isinstance(v, dict))
        print(f"  {name:<16} {sig}  hits {m['end_stop_hits']}")
    print("lumped closed loop (X): least damped oscillatory pole zeta @ Hz, * = unstable")
    for scene, table in res["stability"].items():
        for v, rows in table.items():
            cells = "  ".join(f"{1 / r['dt_s']:>5.0f}Hz {r['min_zeta']:+.4f}@{r['min_zeta_hz']:.1f}{'*' if not r['stable'] else ' '}"
                              for r in rows)
            print(f"  {scene:<12} {v:<11} {cells}")
