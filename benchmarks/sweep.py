"""Benchmark: the thesis' full lock-in grid on the twin (hand unit, 0.2-25 Hz every 0.1 Hz, 10 periods).

Prints the wall time at the scene's own 1e-4 s step and at 2e-4 s, the simulated time, the cost of one
step (bare ``mj_step`` loop and ``mujoco.batch`` per simulation), the fitted features against the twin's
linearization, and the testbed's own sine-dwell time for the same grid. Last line: one JSON object.

    python benchmarks/sweep.py [--scene hand_unit_x] [--skip-fine] [--friction]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from sysid.sweep import frequency_grid
from twin.identify import default_grid, identify, prepare_sweep
from twin.scenes import home_qpos, load_model


def step_costs(scene: str, friction: bool, n: int = 20000) -> dict:
    model = load_model(scene, friction=friction)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    t = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    loop = (time.perf_counter() - t) / n
    b = mjbatch.Batch(model, nsim=2, nthread=2)
    t = time.perf_counter()
    b.step(nstep=n)
    batch = (time.perf_counter() - t) / n / 2
    return {"mj_step_loop_us": loop * 1e6, "batch_2_threads_us_per_sim_step": batch * 1e6}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="hand_unit_x")
    ap.add_argument("--skip-fine", action="store_true", help="skip the run at the scene's own 1e-4 s step")
    ap.add_argument("--friction", action="store_true",
                    help="bearing friction on, as `oht-twin sweep --friction` (only at the scene's step)")
    args = ap.parse_args()
    out = {"scene": args.scene, "cpus": os.cpu_count(), "friction": args.friction,
           **step_costs(args.scene, args.friction)}
    grid = default_grid(load_model(args.scene))
    f = frequency_grid(*grid)
    out["grid_hz"] = list(grid)
    out["n_frequencies"] = len(f)
    out["testbed_dwell_s"] = float(np.sum(10.0 / f))  # 10 periods per frequency, nothing else
    for label, dt in (("scene_step", None), ("step_2e-4", 2e-4)):
        if (label == "scene_step" and args.skip_fine) or (dt is not None and args.friction):
            continue
        setup = prepare_sweep(args.scene, timestep=dt, friction=args.friction)
        t = time.perf_counter()
        ident = identify(setup, progress=False)
        wall = time.perf_counter() - t
        sw = ident["sweep"]
        errs = ident["features"]["resonance_rel_error"] + ident["features"]["antiresonance_rel_error"]
        out[label] = {"timestep_s": float(setup.model.opt.timestep), "sweep_wall_s": sw.wall_s,
                      "identify_wall_s": wall, "simulated_s": sw.simulated_s,
                      "speed_vs_real_time": sw.simulated_s / sw.wall_s,
                      "max_feature_error_vs_linearization": float(max(errs))}
        print(f"{label}: {sw.simulated_s:.0f} s simulated in {sw.wall_s:.1f} s "
              f"(fit + validation {wall - sw.wall_s:.1f} s); worst feature error {100 * max(errs):.2f} %", flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
