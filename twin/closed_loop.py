"""Closed-loop runs of a scene: disturbance current in, controller on the control VCAs, signals logged.

One MjData stepped by ``mj_step`` (from compiled code for the controllers with kernels,
:mod:`twin.native_step`); names resolved to indices once; the readings are measured by
:class:`twin.sensors.MeasurementModel` (encoders quantized to 1.25 um, every reading one 10 kHz sample late,
as on the FPGA); logs are preallocated.
A run that diverges (non-finite reading, MuJoCo warning, hand unit beyond ``runaway_m``) stops with the
time and the signal. Open loop is the same run with the controller absent (zero control current).
"""
from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from controllers.dobc import DOBC, DoublePI
from controllers.lqg import LQGController
from controllers.shaped_dobc import ShapedDOBC
from twin.clamp_stroke import read_stop
from twin.errors import ControllerFailure, DivergenceError, InputError
from twin.jit import compile_status
from twin.kernels import (
    LOG_CLAMP,
    LOG_ESTIMATE,
    after,
    before,
    lqg_law,
    lqg_read,
    lqg_steps,
    prepare_loop,
    prepare_lqg,
    steps,
    write_back_loop,
    write_back_lqg,
)
from twin.names import Indices, hand_unit_pos
from twin.native_step import MJ_STEP
from twin.physics import Physics
from twin.scenes import load_model
from twin.sensors import MeasurementModel, PositionSensor, quantize_array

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
    #: the FOUP clamp slide's travel from rest [m] (NaN along an axis without a clamp; None: no clamp at all) and
    #: the gap to its ends [m] (inf: unlimited stroke)
    clamp_travel: np.ndarray | None = None
    clamp_gap_m: np.ndarray | None = None

    @property
    def clamp_impacts(self) -> int:
        """How many times the FOUP reached its clamp's ends (entries into ``|travel| >= gap``, all axes; 0 without a
        clamp)."""
        if self.clamp_travel is None:
            return 0
        with np.errstate(invalid="ignore"):
            on = np.abs(self.clamp_travel) >= self.clamp_gap_m
        return int(np.sum(on[1:] & ~on[:-1]) + np.sum(on[0]))

    def clamp_peaks(self) -> dict:
        """Per axis whose clamp has ends: ``{"clamp_travel_peak_m", "clamp_gap_m"}`` [m], the largest travel from
        rest against the gap (the form of :func:`twin.clamp_stroke.open_loop_clamp`); empty without such a clamp."""
        if self.clamp_travel is None:
            return {}
        return {a: {"clamp_travel_peak_m": float(np.max(np.abs(self.clamp_travel[:, i]))),
                    "clamp_gap_m": float(self.clamp_gap_m[i])}
                for i, a in enumerate(self.axes) if np.isfinite(self.clamp_gap_m[i])}


def run(scene, disturbance_a: np.ndarray, controller=None, *, axes: str = "x", friction: bool = True,
        quantize: bool = True, runaway_m: float = RUNAWAY_M, pose_every: int | None = None,
        compiled: bool = True, sensor: PositionSensor | None = None, accel_seed: int | None = None,
        measurement: MeasurementModel | None = None) -> Run:
    """Drive ``scene`` with ``disturbance_a`` (n, len(axes)) [A] on the actuation VCAs, from ``home``.

    Parameters
    ----------
    controller : object with ``reset(batch)`` and ``step(x_hu, x_mm) -> current``, optional
        None runs open loop (control current zero, magnets resting on their bearings). A controller with
        ``reads_acceleration = True`` is called ``step(x_hu, x_mm, a_hu)``: also the hand-unit accelerometer
        along each axis [m/s^2] (from rest), with the measurement's accelerometer noise (seeded by
        ``accel_seed``, default the measurement's seed), as late as the encoders.
    friction : bool
        Actuation-VCA bearing friction on (the testbed as it is).
    quantize : bool
        Encoder quantization on the controller's measurements (with ``sensor``: on the stroke only).
    measurement : twin.sensors.MeasurementModel, optional
        What the controller reads: the encoders' count, the accelerometer's noise and the loop delay (default:
        the testbed's, :class:`~twin.sensors.MeasurementModel` of the scene).
    sensor : twin.sensors.PositionSensor, optional
        The hand-unit position measurement (quantization, noise, front-end filter; seeded). None: the
        testbed's 1.25 um encoder (as ``quantize`` says), exactly as without the argument. The reading the
        controller got is kept in ``run.extra["measured_hand_unit"]`` [m] (before the one-sample delay).
    pose_every : int, optional
        Also keep body poses and tendon paths every this many samples (for a 3D view), in
        ``run.extra["poses"]`` (``t``, ``xpos``, ``xquat``, ``tendons``).
    compiled : bool
        Run :class:`controllers.dobc.DOBC` / ``DoublePI`` / :class:`controllers.shaped_dobc.ShapedDOBC` /
        :class:`controllers.lqg.LQGController` (or open loop) through the compiled kernels of
        :mod:`twin.kernels` (same law, ~10x cheaper per sample; the LQG's sums in order, where numpy's
        matrix products may group them otherwise); any other controller has its own ``step`` called from
        Python each sample around the compiled physics step and measurement (the same numbers as False,
        ~2x cheaper). False: the whole loop in Python, the reference the compiled parts are tested against.
        Either way the controller is left as its own steps leave it: after a run that completes, and at a
        divergence up to the sample that diverged.
    """
    model = scene if isinstance(scene, mujoco.MjModel) else load_model(scene, friction=friction)
    dist = np.ascontiguousarray(np.asarray(disturbance_a, dtype=float).reshape(len(disturbance_a), -1))
    if dist.shape[1] != len(axes):
        raise ValueError(f"disturbance has {dist.shape[1]} columns for axes {axes!r}")
    if not np.all(np.isfinite(dist)):
        raise ValueError("disturbance current has non-finite samples")
    idx = Indices(model, axes)
    meas = MeasurementModel(model) if measurement is None else measurement
    physics = Physics.from_model(model)
    physics.reset_to_home()
    data = physics.data.ptr  # the loop steps the raw arrays at the indices resolved above
    n, k_ax = dist.shape
    # the readings at rest, which the logs are relative to
    hu0 = np.array([physics.hand_unit_position(a) for a in axes])
    mm0 = np.array([physics.stroke(a) for a in axes])  # the magnets' encoders at rest: the first readings
    foup0 = np.array([physics.foup_acceleration(a) for a in axes]) if idx.foup is not None else None
    clamp0 = np.where(idx.clamp >= 0, data.qpos[np.maximum(idx.clamp, 0)], 0.0)
    logs = {"hand_unit": np.zeros((n, k_ax)), "moving_mass": np.zeros((n, k_ax)), "current": np.zeros((n, k_ax)),
            "clamp": np.zeros((n, k_ax))}
    if idx.foup is not None:
        logs["foup_acc"] = np.zeros((n, k_ax))
    dt = float(model.opt.timestep)
    poses = _Poses(model, n, pose_every) if pose_every else None
    quantum = meas.resolution if quantize else 0.0
    if sensor is not None and not isinstance(sensor, PositionSensor):
        raise ValueError(f"sensor must be a twin.sensors.PositionSensor, got {type(sensor).__name__}")
    hu_sensor = None if sensor is None else (sensor.quantum_m, sensor.sos(dt), sensor.noise(n, k_ax, dt)
                                             if sensor.noise_density_m_rthz > 0 else None)
    if controller is not None:
        controller.reset(1)
    accel = None
    if getattr(controller, "reads_acceleration", False):
        rng = np.random.default_rng(meas.seed if accel_seed is None else accel_seed)
        noise = meas.accel_noise(rng, (n, k_ax))
        accel = (idx.hu_acc, np.array([physics.hand_unit_acceleration(a) for a in axes]), noise)
    # what either compiled loop packs besides the law: indices, the input, the readings at rest, the measurement
    packed = dict(hu_idx=idx.hu, mm_idx=idx.mm, ctrl_idx=idx.ctrl, dist_idx=idx.dist, foup_idx=idx.foup,
                  disturbance=dist, rest_hu=hu0, rest_foup=foup0, quantum_m=quantum, runaway_m=runaway_m,
                  delay_samples=meas.delay, rest_mm=mm0, clamp_adr=idx.clamp, rest_clamp=clamp0,
                  **({} if hu_sensor is None else dict(hu_quantum_m=hu_sensor[0], hu_sos=hu_sensor[1],
                                                       hu_noise=hu_sensor[2])))
    if compiled and type(controller) is LQGController:
        logs = _lqg_loop(model, data, controller, idx, accel, packed, poses, pose_every, dt, axes)
        t_loop = logs.pop("t_loop")
    elif compiled and (controller is None or type(controller) in (DOBC, DoublePI, ShapedDOBC)):
        loop = prepare_loop(controller, **packed)
        st, log, par = loop
        logs = _kernel_logs(log, idx)
        sd, qp, ctrl = data.sensordata, data.qpos, data.ctrl
        _compile(model, data, loop)
        t_loop = time.perf_counter()

        def keep(done: int) -> None:  # the controller as its own steps would leave it after ``done`` samples
            write_back_loop(loop, controller, done)
            if isinstance(controller, ShapedDOBC) and controller.disturbance_log is not None:
                m = min(done, len(controller.disturbance_log))
                controller.disturbance_log[:m] = log[LOG_ESTIMATE, :m]

        try:
            if MJ_STEP is not None:
                _native_loop(model, data, n, st, log, par, poses, pose_every, dt, axes, runaway_m)
            else:
                for k in range(n):
                    before(k, sd, ctrl, st, log, par)
                    mujoco.mj_step(model, data)
                    if after(k, sd, qp, st, log, par) or data.warning.number.any():
                        _diverged(k, dt, axes, log[0, k], runaway_m)
                    if poses is not None and k % pose_every == 0:
                        poses.take(k // pose_every, data)
        except DivergenceError as exc:  # also at a divergence, as the LQG's: up to the sample that diverged
            keep(n if exc.sample is None else exc.sample + 1)  # the law ran for that sample too
            raise
        keep(n)
    elif compiled:
        loop = prepare_loop(None, **packed)
        logs = _kernel_logs(loop.log, idx)
        _compile(model, data, loop)
        t_loop = time.perf_counter()
        _law_from_python(model, data, controller, loop, idx.ctrl, meas.delay, accel, poses, pose_every, dt, axes,
                         runaway_m)
    else:
        logs["measured"] = np.zeros((n, k_ax))
        t_loop = time.perf_counter()
        _python_loop(model, data, dist, controller, idx, logs, hu0, foup0, quantum, runaway_m, poses, pose_every,
                     hu_sensor, accel, meas.delay, mm0, clamp0)
    loop_s = time.perf_counter() - t_loop
    if data.warning.number.any():
        _diverged(n - 1, dt, axes, logs["hand_unit"][-1], runaway_m)
    mm = logs["moving_mass"]
    lo, hi = idx.mm_range[:, 0], idx.mm_range[:, 1]
    at_stop = (mm <= lo + 1e-5) | (mm >= hi - 1e-5)
    hits = int(np.sum(at_stop[1:] & ~at_stop[:-1]))
    limit = getattr(controller, "limit", np.inf)
    sat = float(np.mean(np.any(np.abs(logs["current"]) >= limit, axis=1))) if controller is not None else 0.0
    extra = {"loop_wall_s": loop_s, "measured_hand_unit": logs["measured"]}
    if poses is not None:
        extra["poses"] = poses.as_dict(dt)
    clamp, gap = None, None
    if np.any(idx.clamp >= 0):  # NaN along an axis without a clamp slide
        clamp = np.where(idx.clamp >= 0, logs["clamp"], np.nan)
        gap = np.array([np.inf if (stop := read_stop(model, a)) is None else stop.gap_m for a in axes])
    return Run(np.arange(n) * dt, logs["hand_unit"], mm, logs.get("foup_acc"), logs["current"], dist, hits, sat,
               axes, extra, clamp, gap)


def _kernel_logs(log: np.ndarray, idx: Indices) -> dict:
    """The run's logs as views of the kernels' ``log`` rows (:func:`twin.kernels.prepare_loop`)."""
    logs = {"hand_unit": log[0], "moving_mass": log[1], "current": log[2], "measured": log[4],
            "clamp": log[LOG_CLAMP]}
    if idx.foup is not None:
        logs["foup_acc"] = log[3]
    return logs


def _lqg_loop(model, data, controller, idx, accel, packed: dict, poses, pose_every, dt, axes) -> dict:
    """The LQG's run through :func:`twin.kernels.lqg_steps` (or its kernels called from Python where MuJoCo's
    ``mj_step`` cannot be called from compiled code), ``packed`` what :func:`twin.kernels.prepare_loop` takes
    besides the law; the logs as the Python loop keeps them, and ``t_loop`` (the loop's start, after
    compiling)."""
    n = len(packed["disturbance"])
    est = getattr(controller, "estimate_log", None)
    L = prepare_lqg(controller, acc_idx=accel[0], acc_rest=accel[1], acc_noise=accel[2],
                    n_record=0 if est is None else len(est), **packed)
    sd, qp, ctrl, warn = data.sensordata, data.qpos, data.ctrl, data.warning.number
    args = (L.lq, L.xs, L.noise, L.est)
    with compile_status("LQG kernels", before, lqg_law, after, lqg_read, *(() if MJ_STEP is None else (lqg_steps,))):
        before(0, sd, ctrl.copy(), L.state.copy(), L.log.copy(), L.par)
        lqg_law(0, ctrl.copy(), L.state.copy(), L.log.copy(), L.par, L.lq, L.xs.copy(), L.est.copy())
        after(0, sd, qp, L.state.copy(), L.log.copy(), L.par)
        lqg_read(0, sd, L.par, L.lq, L.xs.copy(), L.noise)
        if MJ_STEP is not None:
            lqg_steps(0, 0, MJ_STEP, model._address, data._address, sd, qp, ctrl, L.state, L.log, L.par, warn,
                      *args)
    t_loop = time.perf_counter()
    try:
        _lqg_stretches(model, data, L, n, poses, pose_every, dt, axes, packed["runaway_m"])
    finally:  # the controller as numpy would leave it (also at a divergence): its state and estimates so far
        write_back_lqg(L, controller)
        if est is not None:
            done = min(n, len(est))
            est[:done] = L.est[:done]
    return {**_kernel_logs(L.log, idx), "t_loop": t_loop}


def _lqg_stretches(model, data, L, n, poses, pose_every, dt, axes, runaway_m) -> None:
    """:func:`twin.kernels.lqg_steps` over all ``n`` samples (:func:`_native_loop`), or its kernels called from
    Python sample by sample without ``MJ_STEP``."""
    if MJ_STEP is not None:
        _native_loop(model, data, n, L.state, L.log, L.par, poses, pose_every, dt, axes, runaway_m,
                     stepper=lqg_steps, extra=(L.lq, L.xs, L.noise, L.est))
        return
    sd, qp, ctrl, warn = data.sensordata, data.qpos, data.ctrl, data.warning.number
    for k in range(n):
        before(k, sd, ctrl, L.state, L.log, L.par)
        lqg_law(k, ctrl, L.state, L.log, L.par, L.lq, L.xs, L.est)
        mujoco.mj_step(model, data)
        if after(k, sd, qp, L.state, L.log, L.par) or warn.any():
            _diverged(k, dt, axes, L.log[0, k], runaway_m)
        lqg_read(k, sd, L.par, L.lq, L.xs, L.noise)
        if poses is not None and k % pose_every == 0:
            poses.take(k // pose_every, data)


def _compile(model, data, loop) -> None:
    """Compile :func:`twin.kernels.before` / ``after`` / ``steps`` once per process (or load them from numba's
    disk cache) on copies of ``loop``'s arrays: outside the timed loop, nothing of the run written."""
    st, log, par = loop
    sd, qp, ctrl = data.sensordata, data.qpos, data.ctrl
    with compile_status("closed-loop kernels", before, after, *(() if MJ_STEP is None else (steps,))):
        before(0, sd, ctrl.copy(), st.copy(), log.copy(), par)
        after(0, sd, qp, st.copy(), log.copy(), par)
        if MJ_STEP is not None:
            steps(0, 0, MJ_STEP, model._address, data._address, sd, qp, ctrl, st, log, par, data.warning.number)


def _law_from_python(model, data, controller, loop, ctrl_idx, delay, accel, poses, pose_every, dt, axes,
                     runaway_m) -> None:
    """Any controller's ``step`` called from Python each sample, around the open loop ``loop``'s compiled
    :func:`twin.kernels.before` (the disturbance), ``mj_step`` and :func:`twin.kernels.after` (the measurement):
    :func:`_python_loop`'s loop, sample for sample, without its per-sample numpy. (Not one
    :func:`twin.kernels.steps` call per sample: numba's dispatch of its function argument costs ~20 us a call.)
    The controller reads the readings of ``delay`` samples before (the plant at rest until the first arrives, as
    :func:`twin.kernels.prepare_loop` sets it) and, with ``accel``, the hand-unit accelerometer, handed to it as
    :func:`_python_loop` hands them: one array per ring slot, written after the step that measured it."""
    st, log, par = loop
    n, k_ax = log.shape[1:]
    measured = st[len(st) - 2 * k_ax * delay:].reshape(delay, k_ax, 2)  # the kernels' ring: hand unit, stroke [m]
    ring_hu, ring_mm = measured[:, None, :, 0].copy(), measured[:, None, :, 1].copy()  # (delay, 1, axes)
    ring_acc = np.zeros((delay, 1, k_ax))
    sd, qp, ctrl, warn = data.sensordata, data.qpos, data.ctrl, data.warning.number
    cur = log[2]
    for k in range(n):
        slot = k % delay
        c = _call_law(controller, k, dt, k_ax, ring_hu[slot], ring_mm[slot], None if accel is None else ring_acc[slot])
        cur[k] = c
        ctrl[ctrl_idx] = c
        before(k, sd, ctrl, st, log, par)
        mujoco.mj_step(model, data)
        diverged = after(k, sd, qp, st, log, par) != 0 or warn.any()
        if accel is not None:
            ring_acc[slot, 0] = sd[accel[0]] - accel[1] + accel[2][k]
        ring_hu[slot, 0] = measured[slot, :, 0]
        ring_mm[slot, 0] = measured[slot, :, 1]
        if poses is not None and k % pose_every == 0:
            poses.take(k // pose_every, data)
        if diverged:
            _diverged(k, dt, axes, log[0, k], runaway_m)


def _native_loop(model, data, n, st, log, par, poses, pose_every, dt, axes, runaway_m, *, stepper=steps,
                 extra=()) -> None:
    """The compiled loop (``stepper``: :func:`twin.kernels.steps`, or :func:`twin.kernels.lqg_steps` with its
    ``extra`` arrays) over all ``n`` samples, back in Python only to keep a pose (after sample ``k`` with
    ``k % pose_every == 0``, as the Python loop) or to report a divergence."""
    sd, qp, ctrl, warn = data.sensordata, data.qpos, data.ctrl, data.warning.number
    k = 0
    while k < n:
        end = n if poses is None else min(n, -(-k // pose_every) * pose_every + 1)
        got = stepper(k, end, MJ_STEP, model._address, data._address, sd, qp, ctrl, st, log, par, warn, *extra)
        if got < end:
            _diverged(got, dt, axes, log[0, got], runaway_m)
        if poses is not None and (end - 1) % pose_every == 0:
            poses.take((end - 1) // pose_every, data)
        k = end


def check_output(c, n_axes: int) -> None:
    """A controller's output must be the current of every copy and axis, (batch=1, axes) [A]
    (:class:`~twin.errors.InputError` otherwise, naming the shape it got)."""
    shape = np.shape(c)
    if shape != (1, n_axes):
        raise InputError(f"controller.step returned {type(c).__name__} of shape {shape}; the loop needs the current "
                         f"[A] as an array of shape (batch=1, axes={n_axes})")
    kind = np.asarray(c).dtype
    if kind.kind not in "iuf":
        raise InputError(f"controller.step returned {kind} values; the loop needs the current [A] as real numbers "
                         f"(floats)")


def _call_law(controller, k: int, dt: float, n_axes: int, x_hu, x_mm, a_hu=None) -> np.ndarray:
    """Sample ``k`` of a controller's own ``step`` on its readings (and the accelerometer's ``a_hu`` unless None):
    its current per axis [A]. A wrong shape at the first sample is bad input (:class:`~twin.errors.InputError`);
    a step that raises, or returns a wrong shape later, stops the run (:class:`~twin.errors.ControllerFailure`,
    naming the controller's line that raised), a non-finite current too (:class:`~twin.errors.DivergenceError`)."""
    try:
        c = controller.step(x_hu, x_mm) if a_hu is None else controller.step(x_hu, x_mm, a_hu)
    except Exception as exc:  # the controller's own code (a user's): stop the run there, say what, where and when
        last = traceback.extract_tb(exc.__traceback__)[-1]
        raise ControllerFailure(f"controller.step raised {type(exc).__name__}: {exc} ({Path(last.filename).name}, "
                                f"line {last.lineno}, in {last.name}) at t = {k * dt:.4f} s", sample=k) from exc
    if k == 0:  # a wrong shape or kind of value at the first sample is the controller's make, not its run
        check_output(c, n_axes)
    if np.shape(c) != (1, n_axes):
        raise ControllerFailure(f"controller.step returned {type(c).__name__} of shape {np.shape(c)} at t = "
                                f"{k * dt:.4f} s (shape (batch=1, axes={n_axes}) at the first sample)", sample=k)
    c = np.asarray(c[0])
    if c.dtype.kind not in "iuf":  # complex or text later in a run: its loop cannot play it
        raise ControllerFailure(f"controller.step returned {c.dtype} values at t = {k * dt:.4f} s (real currents [A] "
                                f"at the first sample)", sample=k)
    if not np.isfinite(c).all():
        raise DivergenceError(f"controller.step returned a non-finite current {c.tolist()} A at "
                              f"t = {k * dt:.4f} s", sample=k)
    return c


def _diverged(k: int, dt: float, axes: str, x: np.ndarray, runaway_m: float):
    bad = ~np.isfinite(x) | (np.abs(x) >= runaway_m)
    name = hand_unit_pos(axes[int(np.argmax(bad))]) if bad.any() else "MuJoCo warning"
    raise DivergenceError(f"closed loop diverged at t = {k * dt:.4f} s: {name} = {np.round(x, 6).tolist()} m",
                          sample=k)


class _Poses:
    """Body poses and tendon paths every ``every`` samples, preallocated."""

    def __init__(self, model: mujoco.MjModel, n: int, every: int):
        m = (n + every - 1) // every
        self.every, self.model = every, model
        self.xpos = np.zeros((m, model.nbody, 3))
        self.xquat = np.zeros((m, model.nbody, 4))
        self.tendons: list = [None] * m

    def take(self, j: int, data: mujoco.MjData) -> None:
        self.xpos[j], self.xquat[j] = data.xpos, data.xquat
        pts = data.wrap_xpos.reshape(-1, 3)  # (nwrap x 6) holds the path points 3 by 3
        self.tendons[j] = [pts[data.ten_wrapadr[i]:data.ten_wrapadr[i] + data.ten_wrapnum[i]].copy()
                           for i in range(self.model.ntendon)]

    def as_dict(self, dt: float) -> dict:
        return {"t": np.arange(len(self.xpos)) * self.every * dt, "xpos": self.xpos, "xquat": self.xquat,
                "tendons": self.tendons}


def _python_loop(model, data, dist, controller, idx, logs, hu0, foup0, quantum, runaway_m, poses, pose_every,
                 hu_sensor=None, accel=None, delay=1, mm0=None, clamp0=None):
    """The same loop with ``controller.step`` called from Python (any controller with the interface);
    ``hu_sensor`` = (quantum, sos, noise) of a hand-unit sensor, as in :func:`twin.kernels.prepare_loop`;
    ``accel`` = (sensor rows, reading at rest, noise (n, axes)) of the hand-unit accelerometer for a
    controller that reads it; ``delay`` [samples] the age of the readings the controller acts on (a ring:
    sample k acts on slot k % delay, written after the step of sample k - delay); until the first reading arrives
    the controller reads the plant at rest, the magnets at ``mm0`` [m] (default 0)."""
    n, k_ax = dist.shape
    if delay < 1:
        raise ValueError(f"loop delay {delay!r} must be >= 1 sample (a reading is taken after the step it starts)")
    if hu_sensor is not None:
        hu_q, hsos, hnoise = hu_sensor
        zf = np.zeros((k_ax, len(hsos), 2))  # the sensor filter's state per axis
    measured = logs["measured"]
    ring_hu = np.zeros((delay, 1, k_ax))
    ring_mm = np.zeros((delay, 1, k_ax))
    if mm0 is not None:
        ring_mm[:] = quantize_array(np.asarray(mm0, float), quantum)
    ring_acc = np.zeros((delay, 1, k_ax))
    sd = data.sensordata
    dt = float(model.opt.timestep)
    hu, mm, cur, foup = logs["hand_unit"], logs["moving_mass"], logs["current"], logs.get("foup_acc")
    clamp_on = np.flatnonzero(idx.clamp >= 0)
    clamp_adr, clamp_rest, clamp = idx.clamp[clamp_on], (0.0 if clamp0 is None else clamp0[clamp_on]), logs["clamp"]
    # views of MjData's arrays, fetched once (each attribute access builds a new array): read every sample
    ctrl, qpos, warnings = data.ctrl, data.qpos, data.warning.number
    for k in range(n):
        slot = k % delay
        meas_hu, meas_mm, meas_acc = ring_hu[slot], ring_mm[slot], ring_acc[slot]
        if controller is not None:
            c = _call_law(controller, k, dt, k_ax, meas_hu, meas_mm, None if accel is None else meas_acc)
            cur[k] = c
            ctrl[idx.ctrl] = c
        ctrl[idx.dist] = dist[k]
        mujoco.mj_step(model, data)
        if accel is not None:
            meas_acc[0] = sd[accel[0]] - accel[1] + accel[2][k]
        x = sd[idx.hu] - hu0
        hu[k] = x
        mm[k] = sd[idx.mm]
        if foup is not None:
            foup[k] = sd[idx.foup] - foup0
        clamp[k, clamp_on] = qpos[clamp_adr] - clamp_rest
        if poses is not None and k % pose_every == 0:
            poses.take(k // pose_every, data)
        # what the controller reads ``delay`` samples later: quantized
        if hu_sensor is not None:
            for a in range(k_ax):
                y = x[a]
                for s, (b0, b1, b2, _, a1, a2) in enumerate(hsos):
                    v = b0 * y + zf[a, s, 0]
                    zf[a, s, 0] = b1 * y - a1 * v + zf[a, s, 1]
                    zf[a, s, 1] = b2 * y - a2 * v
                    y = v
                if hnoise is not None:
                    y += hnoise[k, a]
                meas_hu[0, a] = y
            quantize_array(meas_hu[0], hu_q, out=meas_hu[0])
        else:
            quantize_array(x, quantum, out=meas_hu[0])
        quantize_array(mm[k], quantum, out=meas_mm[0])
        measured[k] = meas_hu[0]
        if not (np.abs(x) < runaway_m).all() or warnings.any():  # NaN compares False: a NaN diverges too
            _diverged(k, dt, "".join(idx.axes), x, runaway_m)
