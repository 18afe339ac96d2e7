"""Closed-loop runs of a scene: disturbance current in, controller on the control VCAs, signals logged.

One MjData stepped by ``mj_step``; names resolved to indices once; the encoders are quantized (1.25 um)
and every reading reaches the controller one 10 kHz sample late, as on the FPGA; logs are preallocated.
A run that diverges (non-finite reading, MuJoCo warning, hand unit beyond ``runaway_m``) stops with the
time and the signal. Open loop is the same run with the controller absent (zero control current).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from twin.plant import DivergenceError
from twin.scenes import home_qpos, load_model
from twin.sensors import ENCODER_RESOLUTION_M

#: a hand unit this far from rest means the loop ran away [m]
RUNAWAY_M = 0.02


@dataclass
class Run:
    """Logged signals, one row per 10 kHz sample (``axes`` columns)."""

    t: np.ndarray
    hand_unit: np.ndarray  # [m], true (not quantized)
    moving_mass: np.ndarray  # stroke [m]
    foup_acc: np.ndarray | None  # [m/s^2]
    control_current: np.ndarray  # [A]
    disturbance_current: np.ndarray  # [A]
    end_stop_hits: int
    saturation_fraction: float
    axes: str
    extra: dict = field(default_factory=dict)


class _Indices:
    def __init__(self, model: mujoco.MjModel, axes: str):
        adr = lambda name: int(model.sensor_adr[model.sensor(name).id])  # noqa: E731
        self.hu = np.array([adr(f"hand_unit_pos_{a}") for a in axes])
        self.mm = np.array([adr(f"moving_mass_pos_{a}") for a in axes])
        self.foup = (np.array([adr("foup_acc") + "xyz".index(a) for a in axes])
                     if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "foup_acc") >= 0 else None)
        self.ctrl = np.array([model.actuator(f"control_{a}").id for a in axes])
        self.dist = np.array([model.actuator(f"disturbance_{a}").id for a in axes])
        self.mm_range = np.array([model.jnt_range[model.joint(f"moving_mass_{a}").id] for a in axes])


def run(scene, disturbance_a: np.ndarray, controller=None, *, axes: str = "x", friction: bool = True,
        quantize: bool = True, runaway_m: float = RUNAWAY_M, pose_every: int | None = None) -> Run:
    """Drive ``scene`` with ``disturbance_a`` (n, len(axes)) [A] on the actuation VCAs, from ``home``.

    Parameters
    ----------
    controller : object with ``reset(batch)`` and ``step(x_hu, x_mm) -> current``, optional
        None runs open loop (control current zero, magnets resting on their bearings).
    friction : bool
        Actuation-VCA bearing friction on (the testbed as it is).
    quantize : bool
        Encoder quantization on the controller's measurements.
    pose_every : int, optional
        Also keep body poses and tendon paths every this many samples (for a 3D view), in
        ``run.extra["poses"]`` (``t``, ``xpos``, ``xquat``, ``tendons``).
    """
    model = scene if isinstance(scene, mujoco.MjModel) else load_model(scene, friction=friction)
    dist = np.asarray(disturbance_a, dtype=float).reshape(len(disturbance_a), -1)
    if dist.shape[1] != len(axes):
        raise ValueError(f"disturbance has {dist.shape[1]} columns for axes {axes!r}")
    idx = _Indices(model, axes)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model)
    mujoco.mj_forward(model, data)
    n, k_ax = dist.shape
    hu0 = data.sensordata[idx.hu].copy()
    foup0 = data.sensordata[idx.foup].copy() if idx.foup is not None else None
    hu = np.empty((n, k_ax))
    mm = np.empty((n, k_ax))
    foup = np.empty((n, k_ax)) if idx.foup is not None else None
    cur = np.zeros((n, k_ax))
    meas_hu = np.zeros((1, k_ax))
    meas_mm = np.zeros((1, k_ax))
    res = ENCODER_RESOLUTION_M if quantize else 0.0
    limit = np.inf
    if controller is not None:
        controller.reset(1)
        limit = getattr(controller, "limit", np.inf)
    sat = 0
    sd = data.sensordata
    dt = float(model.opt.timestep)
    n_pose = (n + pose_every - 1) // pose_every if pose_every else 0
    xpos = np.zeros((n_pose, model.nbody, 3))
    xquat = np.zeros((n_pose, model.nbody, 4))
    tendons: list = []
    for k in range(n):
        if controller is not None:
            c = controller.step(meas_hu, meas_mm)[0]
            cur[k] = c
            data.ctrl[idx.ctrl] = c
            sat += bool(np.any(np.abs(c) >= limit))
        data.ctrl[idx.dist] = dist[k]
        mujoco.mj_step(model, data)
        x = sd[idx.hu] - hu0
        hu[k] = x
        mm[k] = sd[idx.mm]
        if foup is not None:
            foup[k] = sd[idx.foup] - foup0
        if pose_every and k % pose_every == 0:
            j = k // pose_every
            xpos[j], xquat[j] = data.xpos, data.xquat
            pts = data.wrap_xpos.reshape(-1, 3)  # (nwrap x 6) holds the path points 3 by 3
            tendons.append([pts[data.ten_wrapadr[i]:data.ten_wrapadr[i] + data.ten_wrapnum[i]].copy()
                            for i in range(model.ntendon)])
        # what the controller reads next sample: quantized, one sample late
        if res:
            meas_hu[0] = np.round(x / res) * res
            meas_mm[0] = np.round(mm[k] / res) * res
        else:
            meas_hu[0], meas_mm[0] = x, mm[k]
        if not (np.all(np.isfinite(x)) and np.all(np.abs(x) < runaway_m)) or data.warning.number.any():
            name = f"hand_unit_pos_{axes[int(np.argmax(~np.isfinite(x) | (np.abs(x) >= runaway_m)))]}"
            raise DivergenceError(f"closed loop diverged at t = {k * dt:.4f} s: {name} = {x.tolist()} m")
    lo, hi = idx.mm_range[:, 0], idx.mm_range[:, 1]
    at_stop = (mm <= lo + 1e-5) | (mm >= hi - 1e-5)
    hits = int(np.sum(at_stop[1:] & ~at_stop[:-1]))
    extra = {}
    if pose_every:
        extra["poses"] = {"t": np.arange(n_pose) * pose_every * dt, "xpos": xpos, "xquat": xquat, "tendons": tendons}
    return Run(np.arange(n) * dt, hu, mm, foup, cur, dist, hits, sat / n if controller is not None else 0.0, axes,
               extra)
