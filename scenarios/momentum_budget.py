"""Momentum budget (eq 5.1): what the control VCA can give vs what the largest open-loop FOUP peak takes."""
from __future__ import annotations

import sys

from controllers.dobc import PEAK_FORCE_N
from twin import experiment
from twin.closed_loop import run
from twin.io import write_json

SCENE = "foup_xy"
#: section 5.2: 0.86 N s available; the multi-axis X FOUP peak (~1.2 s) needs 0.077 m/s x 12 kg = 0.924 N s
THESIS = {"available_ns": 0.86, "needed_ns": 0.924, "delta_v_mps": 0.077, "mass_kg": 12.0}

def main(argv: list[str] | None = None) -> int:
    args = experiment.scenario_parser(__doc__, gains=False).parse_args(argv)
    model, dist, out = experiment.start(args, SCENE, "momentum_budget")
    open_loop = run(model, dist.current_a, None, axes=dist.axes)
    magnets = [model.jnt_bodyid[model.joint(f"moving_mass_{a}").id] for a in dist.axes]
    # what the control VCAs push against: the hand unit's subtree without the magnets (hand unit + FOUP)
    mass = float(model.body_subtreemass[model.body("hand_unit").id] - sum(model.body_mass[b] for b in magnets))
    stroke = float(model.jnt_range[model.joint("moving_mass_x").id][1])
    m_mm = float(model.body_mass[magnets[0]])
    available = experiment.actuator_momentum_ns(stroke, m_mm, PEAK_FORCE_N)
    needed = {a: experiment.peak_momentum(open_loop.t, open_loop.foup_acc[:, i], mass)
              for i, a in enumerate(dist.axes)}
    res = experiment.results({"open_loop": open_loop}, "open_loop",
                             extra={"scene": SCENE, "disturbance": dist.source, "moving_mass_kg": m_mm,
                                    "stroke_m": stroke, "force_n": PEAK_FORCE_N, "mass_moved_kg": mass,
                                    "available_ns": available, "needed": needed, "thesis": THESIS})
    write_json(out / "results.json", res)
    print(f"available (eq 5.1): sqrt(2 x {stroke * 1e3:.1f} mm x {m_mm:g} kg x {PEAK_FORCE_N:g} N) = "
          f"{available:.3f} N s   (thesis 0.86)")
    for a, n in needed.items():
        verdict = "exceeds" if n["momentum_ns"] > available else "within"
        print(f"needed, FOUP {a} peak {n['acc_peak_mps2']:+.2f} m/s^2 at {n['t_peak_s']:.2f} s: dv "
              f"{n['delta_v_mps']:+.4f} m/s x {mass:.1f} kg = {n['momentum_ns']:.3f} N s ({verdict} the budget; "
              f"thesis 0.077 m/s -> 0.924 N s)")
    print(f"wrote {out}")
    return 0

if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
