"""Benchmark: a scenario's disturbance (the ILC of a synthetic reference on a scene) learnt afresh against read
back from twin.disturbance_cache, in one run, with a cache folder of its own (deleted at the end).

Prints, per seed, the wall time of ``plan_disturbance(...).realize()`` with the cache off, on a cold cache
(learns and writes) and on a warm one (reads), checks that all three currents are the same bytes, and ends
with one JSON object.

    python benchmarks/disturbance_cache.py [--scene foup_xy] [--seeds 0,1]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time

from twin import disturbance_cache as dc
from twin.disturbance import plan_disturbance
from twin.harness import parse_seeds


def _realize(scene: str, seed: int):
    t = time.perf_counter()
    cur = plan_disturbance(scene, seed=seed).realize().current_a
    return time.perf_counter() - t, cur


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="foup_xy")
    ap.add_argument("--seeds", default="0,1")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    folder = tempfile.mkdtemp(prefix="oht-twin-bench-cache-")
    rows = []
    try:
        _realize(args.scene, seeds[0])  # imports and numba kernels warm, outside the timings
        for seed in seeds:
            os.environ[dc.ENV] = "off"
            off_s, off = _realize(args.scene, seed)
            os.environ[dc.ENV] = folder
            cold_s, cold = _realize(args.scene, seed)
            warm_s, warm = _realize(args.scene, seed)
            same = off.tobytes() == cold.tobytes() == warm.tobytes()
            rows.append({"seed": seed, "off_s": off_s, "cold_s": cold_s, "warm_s": warm_s, "identical": same})
            print(f"{args.scene} seed {seed}: cache off {off_s:.2f} s, cold {cold_s:.2f} s, warm {warm_s:.3f} s "
                  f"({off_s / warm_s:.0f}x), same current: {same}")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    print(json.dumps({"scene": args.scene, "runs": rows}))


if __name__ == "__main__":
    main()
