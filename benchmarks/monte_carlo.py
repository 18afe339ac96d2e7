"""Benchmark: Monte Carlo draws on foup_xy, the batch runner (draws side by side on threads) against sequential runs.

Each draw is an open-loop and a closed-loop run of a perturbed plant on the same disturbance (a 1 s, 9 Hz
burst; no ILC). Reports draws/min and us per simulated sample (one 10 kHz step of one simulation) for
the batch runner at several chunk sizes, for ``twin.closed_loop.run`` per draw one after the other
(``loop_us`` leaves its per-run setup out), and for a bare ``mujoco.batch.Batch.step`` loop of the same
perturbed plants with no controller and no logging: the physics alone on the same threads. Last line: one
JSON object, with the batch runner's throughput over the sequential one and over the bare batch loop.

    python benchmarks/monte_carlo.py [--draws 8] [--samples 10000] [--threads 2]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np
from mujoco import batch as mjbatch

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
    models = [mc.perturbed_model(model, d.factors) for d in draws]
    bare = mjbatch.Batch(model, nsim=2 * len(models), nthread=max(1, min(args.threads, 2 * len(models))))
    bare.set_models(models + models)
    bare.reset(keyframe=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home"))
    t0 = time.perf_counter()
    for _ in range(args.samples):
        bare.step()
    wall = time.perf_counter() - t0
    out["bare_batch_step"] = {"draws_per_min": 60 * args.draws / wall, "us_per_sim_sample": 1e6 * wall / sim_samples}
    best = out[f"batch_{args.draws}"]["us_per_sim_sample"]
    out["batch_over_sequential"] = out["sequential"]["us_per_sim_sample"] / best
    out["batch_over_bare_batch_step"] = out["bare_batch_step"]["us_per_sim_sample"] / best
    for k, v in out.items():
        if isinstance(v, dict):
            print(f"{k:<11} {v['draws_per_min']:7.1f} draws/min  {v['us_per_sim_sample']:7.2f} us per simulated sample"
                  + (f" (loop only {v['loop_us_per_sim_sample']:.2f})" if "loop_us_per_sim_sample" in v else ""))
    print(f"batch runner at {args.draws} draws: {out['batch_over_sequential']:.2f}x the sequential throughput, "
          f"{out['batch_over_bare_batch_step']:.2f}x a bare Batch.step loop")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
