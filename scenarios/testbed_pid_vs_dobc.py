"""Double PI vs DOBC on the testbed-hand unit (Figures 4-4 and 4-7, Table 4.2, the 30 % threshold)."""
from __future__ import annotations

import sys
from dataclasses import asdict

import numpy as np

from twin import experiment
from twin.closed_loop import run
from twin.io import save_figure, write_json
from twin.recording import write_recording
from twin.tuning import TWIN_TUNING, thesis_dobc, twin_dobc, twin_pid

SCENE = "hand_unit_x"
Q_RAD_S = 150.0
THESIS = {"open_loop_peak_um": 870.0, "pid_peak_um": 315.0, "dobc_peak_um": 222.5, "pid_reduction": 0.64,
          "dobc_reduction": 0.74}


def controllers(model, gains=None) -> dict:
    """Twin-tuned double PI and DOBC (``pid``, ``dobc``; their PI gains replaced by ``gains`` if given), and
    the thesis' recipes as printed (``pid_thesis``: section 4.2.1's gains; ``dobc_thesis``: eq 4.1's recipe
    on this scene's lumped X1/F, Tustin at 10 kHz)."""
    from controllers.dobc import DoublePI

    return {"pid": twin_pid(model, "x", gains=gains), "dobc": twin_dobc(model, "x", "tustin", gains=gains),
            "pid_thesis": DoublePI(float(model.opt.timestep)),
            "dobc_thesis": thesis_dobc(model, "x", Q_RAD_S, "tustin")}


def figure(runs: dict, threshold_m: float):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4))
    for (name, r), style in zip(((k, runs[k]) for k in ("open_loop", "pid", "dobc")), ("k-", "r-", "y-")):
        ax.plot(r.t, r.hand_unit[:, 0] * 1e6, style, lw=0.9, label=name.replace("_", " "))
    ax.axhspan(-threshold_m * 1e6, threshold_m * 1e6, color="b", alpha=0.12, label="30 % of the open-loop peak")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("x_HU [um]")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    args = experiment.scenario_parser(__doc__).parse_args(argv)
    model, dist, out = experiment.start(args, SCENE, "testbed_pid_vs_dobc",
                                        lambda m, g: {k: v for k, v in controllers(m, g).items() if k in ("pid", "dobc")})
    ctls = controllers(model, args.pi_gains)
    runs = experiment.run_each(
        {"open_loop": lambda: run(model, dist.current_a, None, pose_every=100),
         **{name: (lambda c=c, name=name: run(model, dist.current_a, c, pose_every=100 if name == "dobc" else None))
            for name, c in ctls.items()}}, out, {"scene": SCENE, "disturbance": dist.source})
    ol = runs["open_loop"].hand_unit[:, 0]
    threshold = 0.3 * float(np.max(np.abs(ol)))
    table = experiment.peak_ratios(runs["open_loop"].t, ol, {k: runs[k].hand_unit[:, 0] for k in ("pid", "dobc")})
    within = {k: bool(np.max(np.abs(runs[k].hand_unit[:, 0])) <= threshold) for k in ("pid", "dobc")}
    other = {k: experiment.results(runs, k)["metrics"] for k in ("pid", "pid_thesis", "dobc_thesis")}
    res = experiment.results(runs, "dobc", extra={"scene": SCENE, "disturbance": dist.source, "table_4_2": table,
                                                  "threshold_30_percent_m": threshold, "within_threshold": within,
                                                  "pid_metrics": other["pid"], "thesis_recipe_metrics": other,
                                                  "tuning": asdict(TWIN_TUNING), "thesis": THESIS,
                                                  "gains_si": None if args.pi_gains is None else asdict(args.pi_gains)})
    write_recording(out / "recording.rrd", {k: runs[k] for k in ("open_loop", "pid", "dobc")},
                    title="testbed_pid_vs_dobc", model=model, poses=runs["dobc"].extra["poses"])
    save_figure(figure(runs, threshold), out / "testbed_pid_vs_dobc.png")
    write_json(out / "results.json", res)
    print(f"{'peak':>4} {'t [s]':>6} {'open [um]':>10} {'PID [um]':>9} {'DOBC [um]':>10} {'PID ratio':>10} {'DOBC ratio':>11}")
    for k, r in enumerate(table, 1):
        print(f"{k:>4} {r['t_s']:>6.2f} {r['open_loop_m'] * 1e6:>10.1f} {r['pid_m'] * 1e6:>9.1f} "
              f"{r['dobc_m'] * 1e6:>10.1f} {r['pid_ratio']:>10.3f} {r['dobc_ratio']:>11.3f}")
    for name in ("pid", "dobc", "pid_thesis", "dobc_thesis"):
        m = res["metrics"] if name == "dobc" else other[name]
        hit = within.get(name)
        print(f"{name}: largest peak {m['hand_unit_x']['open_loop_peak'] * 1e6:.0f} -> "
              f"{m['hand_unit_x']['closed_loop_peak'] * 1e6:.0f} um ({100 * m['hand_unit_x']['reduction']:+.0f} %), "
              f"end-stop hits {m['end_stop_hits']}" + ("" if hit is None else f", within 30 %: {hit}"))
    print("thesis: PID 870 -> 315 um (64 %), DOBC 870 -> 222.5 um (74 %), DOBC always within 30 %")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
