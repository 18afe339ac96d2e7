"""Benchmark: Monte Carlo draws on foup_xy, batched (mujoco.batch + numpy DOBC) against sequential runs.

Each draw is an open-loop and a closed-loop run of a perturbed plant on the same disturbance (a 1 s, 9 Hz
burst; no ILC). Reports draws/min and us per simulated sample (one 10 kHz step of one simulation) for
the batched runner at several chunk sizes and for ``twin.closed_loop.run`` per draw, whose wall time
includes its per-run kernel compilation (``loop_us`` leaves that out). Last line: one JSON object.

    python benchmarks/monte_carlo.py [--draws 8] [--samples 10000] [--threads 2]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from twin.closed_loop import run
from twin.scenes import load_model
from twin.studies import monte_carlo as mc


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=8)
    ap.add_argument("--samples", type=int, default=10000)
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    model = load_model("foup_xy", friction=True)
    t = np.arange(args.samples) * float(model.opt.timestep)
    c = 0.8 * np.sin(2 * np.pi * 9 * t) * np.exp(-((t - t[-1] / 2) / (t[-1] / 4)) ** 2)
    study = mc.Study("foup_xy", "xy", {0: np.column_stack([c, 0.6 * c])}, nthread=args.threads)
    study.controller()  # designed once per process, outside the timing
    draws = mc.make_draws(model, args.draws, seed=0, spread=0.2, seeds=[0])
    sim_samples = 2 * args.samples * args.draws
    out = {"scene": "foup_xy", "draws": args.draws, "samples": args.samples, "threads": args.threads,
           "load_average_1min": os.getloadavg()[0]}
    for size in sorted({1, min(4, args.draws), args.draws}):
        t0 = time.perf_counter()
        mc.run_draws(study, draws, size, progress=False)
        wall = time.perf_counter() - t0
        out[f"batch_{size}"] = {"draws_per_min": 60 * args.draws / wall, "us_per_sim_sample": 1e6 * wall / sim_samples}
    t0 = time.perf_counter()
    loop = 0.0
    for d in draws:
        m = mc.perturbed_model(model, d.factors)
        loop += run(m, study.disturbances[0], None, axes="xy").extra["loop_wall_s"]
        loop += run(m, study.disturbances[0], study.controller(), axes="xy").extra["loop_wall_s"]
    wall = time.perf_counter() - t0
    out["sequential"] = {"draws_per_min": 60 * args.draws / wall, "us_per_sim_sample": 1e6 * wall / sim_samples,
                         "loop_us_per_sim_sample": 1e6 * loop / sim_samples}
    for k, v in out.items():
        if isinstance(v, dict):
            print(f"{k:<11} {v['draws_per_min']:7.1f} draws/min  {v['us_per_sim_sample']:7.2f} us per simulated sample"
                  + (f" (loop only {v['loop_us_per_sim_sample']:.2f})" if "loop_us_per_sim_sample" in v else ""))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
