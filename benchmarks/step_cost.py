"""Benchmark: where a physics step of each scene goes, beside a reference model of the same size.

For every scene (friction on, as the closed loops run it; the FOUP scenes with their clamp ends) and for a
reference model built here with the same bodies, joints and degrees of freedom but no tendons, sensors,
actuators or constraints (``reference_model``), a bare ``mj_step`` loop is timed (best of ``--repeats``) and
MuJoCo's own stage timers (``MjData.timer``) split it: position (kinematics, inertia, constraint making),
velocity, actuation, constraint solver, and the integrator's advance; what is left of ``forward`` is the
acceleration and the sensors. Then what single parts of ``scene_foup_xy`` cost: the step with bearing friction
off, without the accelerometers, with Euler instead of implicitfast, without the world's static geoms. Those
variants change the physics (or the viewer), so they are measurements, not options.

Prints a table and, last, one JSON object with ``ratio_to_reference`` per scene (the goal: <= 1.5 for
``foup_xy``).

    python benchmarks/step_cost.py [--steps 20000] [--repeats 3]
"""
from __future__ import annotations

import argparse
import json
import os
import time

import mujoco

from twin.scenes import SCENES, load_model, resolve_scene

#: the leaf stages of MuJoCo's step timers, by the name printed
STAGES = {"kinematics": mujoco.mjtTimer.mjTIMER_POS_KINEMATICS, "inertia": mujoco.mjtTimer.mjTIMER_POS_INERTIA,
          "collision": mujoco.mjtTimer.mjTIMER_POS_COLLISION, "constraint make": mujoco.mjtTimer.mjTIMER_POS_MAKE,
          "constraint project": mujoco.mjtTimer.mjTIMER_POS_PROJECT, "velocity": mujoco.mjtTimer.mjTIMER_VELOCITY,
          "actuation": mujoco.mjtTimer.mjTIMER_ACTUATION, "constraint solve": mujoco.mjtTimer.mjTIMER_CONSTRAINT,
          "advance": mujoco.mjtTimer.mjTIMER_ADVANCE}


def reference_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """The same kinematic tree as ``model`` (each body with its joints' types and axes, one box per body, the
    bodies' masses), joint springs and dampers, the same timestep and integrator; nothing else."""
    spec = mujoco.MjSpec()
    spec.option.timestep = model.opt.timestep
    spec.option.integrator = model.opt.integrator
    bodies = {0: spec.worldbody}
    for b in range(1, model.nbody):
        parent = bodies[int(model.body_parentid[b])]
        body = parent.add_body(pos=model.body_pos[b], quat=model.body_quat[b])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], contype=0, conaffinity=0,
                      mass=float(model.body_mass[b]))
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                body.add_freejoint()
            else:
                joint = body.add_joint(type=mujoco.mjtJoint(model.jnt_type[j]), axis=model.jnt_axis[j])
                joint.stiffness = [1000.0, 0.0, 0.0]
                joint.damping = [1.0, 0.0, 0.0]
        bodies[b] = body
    return spec.compile()


def step_cost(model: mujoco.MjModel, steps: int, repeats: int) -> dict:
    """Best wall time of a bare ``mj_step`` [us] over ``repeats`` loops of ``steps`` and the stage split [us]."""
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(1000):
        mujoco.mj_step(model, data)
    best, split = float("inf"), None
    for _ in range(repeats):
        for t in range(len(data.timer)):
            data.timer[t].duration, data.timer[t].number = 0.0, 0
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(model, data)
        wall = (time.perf_counter() - t0) / steps
        if wall < best:  # the stage split of the quietest loop
            best, split = wall, _split(data)
    return {"us": 1e6 * best, **split, "nefc": int(data.nefc)}


def _split(data: mujoco.MjData) -> dict:
    """Per-step stage times [us] from the timers of the loop just run."""
    def us(t):
        return 1e6 * data.timer[t].duration / max(1, data.timer[t].number)

    per = {name: us(t) for name, t in STAGES.items()}
    inside = sum(v for k, v in per.items() if k != "advance")
    per["acceleration + sensors + rest"] = max(0.0, us(mujoco.mjtTimer.mjTIMER_FORWARD) - inside)
    return {"timed_step_us": us(mujoco.mjtTimer.mjTIMER_STEP), "stages_us": per}


def variant(edit) -> mujoco.MjModel:
    """``scene_foup_xy`` edited by ``edit(spec)``, friction on."""
    spec = mujoco.MjSpec.from_file(str(resolve_scene("foup_xy")))
    edit(spec)
    model = spec.compile()
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    return model


def _no_accelerometers(spec):
    for s in list(spec.sensors):
        if s.type == mujoco.mjtSensor.mjSENS_ACCELEROMETER:
            spec.delete(s)


def _euler(spec):
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER


def _no_world_geoms(spec):
    for g in list(spec.worldbody.geoms):
        spec.delete(g)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    out = {"steps": args.steps, "repeats": args.repeats, "load_average_1min": os.getloadavg()[0], "scenes": {}}
    for scene in SCENES:
        model = load_model(scene, friction=True)
        ref = reference_model(model)
        s, r = step_cost(model, args.steps, args.repeats), step_cost(ref, args.steps, args.repeats)
        top = max(s["stages_us"], key=s["stages_us"].get)
        out["scenes"][scene] = {"nv": model.nv, "nbody": model.nbody, "ntendon": model.ntendon,
                                "nsensor": model.nsensor, "scene": s, "reference": r,
                                "ratio_to_reference": s["us"] / r["us"], "dominant_stage": top}
        print(f"{scene}: {s['us']:.2f} us per step, reference model of the same tree {r['us']:.2f} us: "
              f"{s['us'] / r['us']:.2f}x; most time in {top}")
        for name in s["stages_us"]:
            print(f"    {name:<30} {s['stages_us'][name]:6.2f} us   (reference {r['stages_us'][name]:5.2f})")
    friction_off = load_model("foup_xy", friction=False)
    parts = {"bearing friction off": friction_off, "no accelerometers": variant(_no_accelerometers),
             "Euler integrator": variant(_euler), "no static world geoms": variant(_no_world_geoms)}
    base = out["scenes"]["foup_xy"]["scene"]["us"]
    out["foup_xy_parts"] = {}
    print("foup_xy, what single parts cost (each a different model; not options):")
    for name, model in parts.items():
        us = step_cost(model, args.steps, args.repeats)["us"]
        out["foup_xy_parts"][name] = {"us": us, "saves_us": base - us}
        print(f"    {name:<30} {us:6.2f} us   (saves {base - us:5.2f})")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
