"""Double PI vs open loop on the hand unit (Figure 4-3: step, 3/8/20 Hz sines; Figure 4-4: the profile)."""
from __future__ import annotations

import sys

import numpy as np

from controllers.dobc import THESIS_GAINS, DoublePI
from twin import experiment
from twin.closed_loop import run
from twin.io import save_figure, write_json
from twin.recording import write_recording

SCENE = "hand_unit_x"
THESIS = {"open_loop_peak_um": 870.0, "pid_peak_um": 315.0, "reduction": 0.64}


def cases(model, seconds: float) -> dict[str, np.ndarray]:
    """Figure 4-3's inputs on the actuation VCA: a 0.5 A step and 0.5 A sines at 3, 8 and 20 Hz [A]."""
    dt = float(model.opt.timestep)
    t = np.arange(int(round(seconds / dt))) * dt
    out = {"step": np.where(t >= 0.1, 0.5, 0.0)[:, None]}
    for f in (3.0, 8.0, 20.0):
        out[f"sine_{f:g}hz"] = (0.5 * np.sin(2 * np.pi * f * t) * np.clip(t / 0.2, 0, 1))[:, None]
    return out


def figure(rows: dict):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 2.2 * len(rows)), sharex=False)
    for ax, (name, (ol, pi)) in zip(axes, rows.items()):
        ax.plot(ol.t, ol.hand_unit[:, 0] * 1e6, "k-", lw=0.9, label="open loop")
        ax.plot(pi.t, pi.hand_unit[:, 0] * 1e6, "r-", lw=0.9, label="double PI")
        ax.set_ylabel("x_HU [um]")
        ax.set_title(name.replace("_", " "), fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    args = experiment.scenario_parser(__doc__).parse_args(argv)
    model, dist, out = experiment.start(args, SCENE, "pid_simulation",
                                        lambda m, g: {"pid": DoublePI(float(m.opt.timestep), 1, g)})
    dt = float(model.opt.timestep)
    gains = THESIS_GAINS if args.pi_gains is None else args.pi_gains
    rows, table = {}, {}
    for name, d in cases(model, 2.0).items():
        ol, pi = run(model, d, None), run(model, d, DoublePI(dt, 1, gains))
        rows[name] = (ol, pi)
        # the whole step response; the sines once they are steady
        sel = slice(None) if name == "step" else slice(len(d) // 2, None)
        table[name] = {"open_loop_peak_m": float(np.max(np.abs(ol.hand_unit[sel]))),
                       "pid_peak_m": float(np.max(np.abs(pi.hand_unit[sel])))}
    runs = {"open_loop": run(model, dist.current_a, None, pose_every=100),
            "pid": run(model, dist.current_a, DoublePI(dt, 1, gains), pose_every=100)}
    res = experiment.results(runs, "pid", extra={"scene": SCENE, "disturbance": dist.source, "cases": table,
                                                  "thesis": THESIS})
    write_recording(out / "recording.rrd", runs, title="pid_simulation", model=model,
                    poses=runs["pid"].extra["poses"])
    save_figure(figure({**rows, "profile": (runs["open_loop"], runs["pid"])}), out / "pid_simulation.png")
    write_json(out / "results.json", res)
    print(f"{'case':<12} {'open loop [um]':>15} {'double PI [um]':>15}")
    for name, r in table.items():
        print(f"{name:<12} {r['open_loop_peak_m'] * 1e6:>15.1f} {r['pid_peak_m'] * 1e6:>15.1f}")
    m = res["metrics"]["hand_unit_x"]
    print(f"{'profile':<12} {m['open_loop_peak'] * 1e6:>15.1f} {m['closed_loop_peak'] * 1e6:>15.1f}   reduction "
          f"{100 * m['reduction']:.0f} % (thesis: 870 -> 315 um, 64 %); end-stop hits "
          f"{res['metrics']['end_stop_hits']}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
