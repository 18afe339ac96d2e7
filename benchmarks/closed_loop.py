"""Benchmark: a closed-loop two-axis DOBC run on foup_xy against a bare mj_step loop, in one run (and the
shaped DOBC and the LQG, compiled and from Python; a controller of a user's own that commands nothing, its
``step`` from Python around the compiled step and measurement and with the whole loop in Python; and the open
loop the ILC plays, one ``TwinPlant`` copy, compiled and from Python).

Prints us/step of both and their ratio (the target: closed loop >= 0.9x the bare loop's speed), and the
wall time of the first and the second ``run()`` call in the process (the first one compiles the kernels of
twin.kernels, or loads them from numba's disk cache: ``kernels_from_disk_cache``). Last line: one JSON
object.

    python benchmarks/closed_loop.py [--steps 20000]
"""
from __future__ import annotations

import argparse
import json
import time

import mujoco
import numpy as np

from twin import kernels
from twin import plant as twin_plant
from twin.closed_loop import run
from twin.design.tuning import twin_dobc, twin_lqg, twin_shaped_dobc
from twin.scenes import home_qpos, load_model


class Idle:
    """A controller of a user's own that commands nothing: it costs what the loop itself costs around ``mj_step``
    (a Python call of ``step`` per sample, the measurement, logging, the divergence check)."""

    def reset(self, batch: int) -> None:
        self.out = np.zeros((batch, 2))

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        return self.out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    model = load_model("foup_xy", friction=True)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    t = time.perf_counter()
    for _ in range(args.steps):
        mujoco.mj_step(model, data)
    bare = (time.perf_counter() - t) / args.steps
    dt = float(model.opt.timestep)
    ctl = twin_dobc(model, "xy")  # the DOBC the FOUP scenarios run (twin.design.tuning)
    dist = 0.2 * np.sin(2 * np.pi * 6.0 * np.arange(args.steps) * dt)[:, None] * np.ones((1, 2))
    t = time.perf_counter()
    closed = run(model, dist, ctl, axes="xy").extra["loop_wall_s"] / args.steps  # kernels compiled before
    first_run = time.perf_counter() - t
    t = time.perf_counter()
    run(model, dist, ctl, axes="xy")
    second_run = time.perf_counter() - t
    from_disk = sum(kernels.before.stats.cache_hits.values()) > 0
    python = run(model, dist, ctl, axes="xy", compiled=False).extra["loop_wall_s"] / args.steps
    idle = run(model, dist, Idle(), axes="xy").extra["loop_wall_s"] / args.steps
    idle_py = run(model, dist, Idle(), axes="xy", compiled=False).extra["loop_wall_s"] / args.steps
    shaped = twin_shaped_dobc(model, "xy")  # the shipped filter: 16 Laguerre states per axis
    run(model, dist[:10], shaped, axes="xy")  # its kernel path compiled (or loaded) outside the timing
    shaped_c = run(model, dist, shaped, axes="xy").extra["loop_wall_s"] / args.steps
    shaped_py = run(model, dist, shaped, axes="xy", compiled=False).extra["loop_wall_s"] / args.steps
    lqg = twin_lqg(model, "xy")
    run(model, dist[:10], lqg, axes="xy")
    lqg_c = run(model, dist, lqg, axes="xy").extra["loop_wall_s"] / args.steps
    lqg_py = run(model, dist, lqg, axes="xy", compiled=False).extra["loop_wall_s"] / args.steps
    plant = twin_plant.TwinPlant(model, inputs=["disturbance_x", "disturbance_y"],
                                 outputs=["hand_unit_acc_x", "hand_unit_acc_y"])
    played, native = {}, twin_plant.MJ_STEP
    for label, step in (("compiled", native), ("python", None)):
        twin_plant.MJ_STEP = step
        plant.reset(1)
        plant.advance(dist[None, :300])  # compiled (or loaded) outside the timing
        plant.reset(1)
        t = time.perf_counter()
        plant.advance(dist[None])
        played[label] = (time.perf_counter() - t) / args.steps
    twin_plant.MJ_STEP = native
    out = {"scene": "foup_xy", "steps": args.steps, "bare_mj_step_us": bare * 1e6, "closed_loop_dobc_us": closed * 1e6,
           "speed_ratio": bare / closed, "numpy_dobc_us": python * 1e6, "numpy_speed_ratio": bare / python,
           "first_run_s": first_run, "second_run_s": second_run, "kernels_from_disk_cache": from_disk,
           "shaped_dobc_us": shaped_c * 1e6, "shaped_speed_ratio": bare / shaped_c,
           "numpy_shaped_dobc_us": shaped_py * 1e6, "lqg_us": lqg_c * 1e6, "lqg_speed_ratio": bare / lqg_c,
           "numpy_lqg_us": lqg_py * 1e6, "idle_python_us": idle * 1e6, "idle_python_speed_ratio": bare / idle,
           "idle_all_python_us": idle_py * 1e6,
           "open_loop_plant_us": played["compiled"] * 1e6, "open_loop_plant_python_us": played["python"] * 1e6}
    print(f"bare mj_step {bare * 1e6:.2f} us/step, closed-loop two-axis DOBC (compiled) {closed * 1e6:.2f} us/step: "
          f"ratio {bare / closed:.2f} (target >= 0.9); numpy controller from Python {python * 1e6:.2f} us/step")
    print(f"run() of {args.steps} steps: first call {first_run:.2f} s (kernels "
          f"{'loaded from the disk cache' if from_disk else 'compiled'}), second call {second_run:.2f} s")
    print(f"shaped DOBC: compiled {shaped_c * 1e6:.2f} us/step (ratio {bare / shaped_c:.2f}), numpy from Python "
          f"{shaped_py * 1e6:.2f} us/step")
    print(f"LQG: compiled {lqg_c * 1e6:.2f} us/step (ratio {bare / lqg_c:.2f}), numpy from Python {lqg_py * 1e6:.2f} "
          "us/step")
    print(f"a controller of your own that commands nothing, its step from Python: {idle * 1e6:.2f} us/step (ratio "
          f"{bare / idle:.2f}: the loop's own cost around mj_step); the whole loop in Python "
          f"{idle_py * 1e6:.2f} us/step")
    print(f"open loop on one TwinPlant copy (the ILC's runs): compiled {played['compiled'] * 1e6:.2f} us/step, "
          f"from Python {played['python'] * 1e6:.2f} us/step")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
