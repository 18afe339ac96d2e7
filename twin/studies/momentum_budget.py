"""The momentum budget of section 5.2: what the control VCA can give (eq 5.1) against what cancelling the
largest open-loop FOUP acceleration peak takes.

The control VCAs push against the hand unit and the FOUP (the hand unit's subtree without the magnets);
cancelling a peak takes its velocity change times that mass (:func:`twin.metrics.peak_momentum`).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco

from controllers.constants import (
    CONTROL_PEAK_FORCE_N,
    HAND_UNIT_AND_FOUP_KG,
    MOMENTUM_AVAILABLE_NS,
    MOMENTUM_DELTA_V_MPS,
    MOMENTUM_NEEDED_NS,
)
from twin.actuator import moved_mass_kg, scene_actuator
from twin.closed_loop import run
from twin.disturbance import Disturbance
from twin.io import write_results
from twin.metrics import momentum_capacity_ns, peak_momentum, peaks

SCENE = "foup_xy"
NAME = "momentum_budget"
#: section 5.2: momentum available, and the multi-axis X FOUP peak's velocity change times hand unit + FOUP
THESIS = {"available_ns": MOMENTUM_AVAILABLE_NS, "needed_ns": MOMENTUM_NEEDED_NS,
          "delta_v_mps": MOMENTUM_DELTA_V_MPS, "mass_kg": HAND_UNIT_AND_FOUP_KG}


@dataclass
class Result:
    """``results.json``'s content and the figures it holds, as fields for printing."""

    results: dict
    moving_mass_kg: float  # one control VCA's magnet [kg]
    stroke_m: float  # its half-stroke [m]
    force_n: float  # its peak force [N]
    mass_moved_kg: float  # what the control VCAs push against [kg]
    available_ns: float  # eq 5.1 [N s]
    needed: dict  # axis -> :func:`twin.metrics.peak_momentum` of the FOUP acceleration


def study(model: mujoco.MjModel, dist: Disturbance) -> Result:
    """The open loop on ``dist``; eq 5.1 for the scene's control VCA at the thesis' peak force, and the
    momentum each axis' largest FOUP acceleration peak takes."""
    open_loop = run(model, dist.current_a, None, axes=dist.axes)
    mass = moved_mass_kg(model, dist.axes)
    act = scene_actuator(model, dist.axes[0])
    stroke, m_mm = act["stroke_m"], act["moving_mass_kg"]
    available = momentum_capacity_ns(stroke, m_mm, CONTROL_PEAK_FORCE_N)
    needed = {a: peak_momentum(open_loop.t, open_loop.foup_acc[:, i], mass) for i, a in enumerate(dist.axes)}
    # no controller runs: open-loop peaks only, since a closed-loop metric would compare the open loop with itself
    res = {"runs": {"open_loop": peaks(open_loop)}, "scene": SCENE, "disturbance": dist.source,
           "moving_mass_kg": m_mm, "stroke_m": stroke, "force_n": CONTROL_PEAK_FORCE_N, "mass_moved_kg": mass,
           "available_ns": available, "needed": needed, "thesis": THESIS, "partial": False}
    return Result(res, m_mm, stroke, CONTROL_PEAK_FORCE_N, mass, available, needed)


def save(s: Result, out: Path) -> None:
    """``results.json`` into ``out``."""
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Eq 5.1's budget and each axis' need, beside the thesis'."""
    print(f"available (eq 5.1): sqrt(2 x {s.stroke_m * 1e3:.1f} mm x {s.moving_mass_kg:g} kg x {s.force_n:g} N) = "
          f"{s.available_ns:.3f} N s   (thesis {THESIS['available_ns']:g})")
    for a, n in s.needed.items():
        verdict = "exceeds" if n["momentum_ns"] > s.available_ns else "within"
        print(f"needed, FOUP {a} peak {n['acc_peak_mps2']:+.2f} m/s^2 at {n['t_peak_s']:.2f} s: dv "
              f"{n['delta_v_mps']:+.4f} m/s x {s.mass_moved_kg:.1f} kg = {n['momentum_ns']:.3f} N s ({verdict} the "
              f"budget; thesis {THESIS['delta_v_mps']:g} m/s -> {THESIS['needed_ns']:g} N s)")
