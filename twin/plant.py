"""The MuJoCo twin behind the :class:`sysid.plant.Plant` interface.

Copies run on a ``mujoco.batch.Batch`` (one thread per core, one state row per copy), from the scene's
``home`` keyframe. Names are resolved to sensordata (or qpos) indices once. When every requested output
is a joint-position sensor the plant reads ``qpos`` and switches MuJoCo's sensor stage off (the values
are identical; a step is ~12 % cheaper, which matters for a 5-million-step sweep).
"""
from __future__ import annotations

import copy
import os
from typing import Sequence

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from twin.errors import DivergenceError, InputError
from twin.jit import compile_status
from twin.names import HOME, disturbance, is_coil, readings
from twin.native_step import MJ_STEP, play
from twin.scenes import load_model
from twin.sensors import MeasurementModel


def output_names(model: mujoco.MjModel) -> list[str]:
    """Every reading a twin plant can return: scalar sensors by name, triaxial ones as ``name_x|y|z``."""
    return list(readings(model))


#: samples from which one copy's stretch is stepped by the compiled loop: calling it costs ~0.1 ms (its
#: arguments typed, the step function among them), a Python loop ~3 us per sample more than the compiled one
_COMPILED_FROM = 256


class TwinPlant:
    """A scene as a plant: coil currents in, sensor readings out.

    Parameters
    ----------
    scene : str or Path or mujoco.MjModel
        Scene short name or file, or an already loaded model.
    inputs : sequence of str, optional
        Actuators driven through ``advance`` (default every ``disturbance_*`` and ``control_*``); the other
        actuators get zero current.
    outputs : sequence of str, optional
        Readings returned (see :func:`output_names`); default all.
    friction : bool
        Enable the actuation-VCA bearing friction.
    measured : bool
        Apply the DAQ's measurement model (:class:`twin.sensors.MeasurementModel`: encoder quantization,
        accelerometer noise and the loop delay), seeded by ``seed``.
    seed : int
        Seed of the accelerometer noise.
    nthread : int, optional
        Batch threads (default: all cores).
    """

    def __init__(self, scene, inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None, *,
                 friction: bool = False, measured: bool = False, seed: int = 0, nthread: int | None = None):
        model = scene if isinstance(scene, mujoco.MjModel) else load_model(scene, friction=friction)
        self.model = model
        self.dt = float(model.opt.timestep)
        actuators = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(model.nu)]
        if inputs is None:
            inputs = [a for a in actuators if is_coil(a)]
        available = output_names(model)
        outputs = available if outputs is None else list(outputs)
        for name, pool, what in [(n, actuators, "input (actuator)") for n in inputs] + \
                                [(n, available, "output (sensor)") for n in outputs]:
            if name not in pool:
                raise InputError(f"scene has no {what} {name!r}; it has {', '.join(pool)}")
        self.inputs, self.outputs = tuple(inputs), tuple(outputs)
        self._ctrl_idx = np.array([actuators.index(n) for n in inputs], dtype=int)
        self.input_limits = model.actuator_ctrlrange[self._ctrl_idx].copy()
        rows = readings(model)
        jointpos = all(model.sensor_type[rows[n][0]] == mujoco.mjtSensor.mjSENS_JOINTPOS for n in outputs)
        if jointpos:
            self._record = "qpos"
            self._out_idx = np.array([model.jnt_qposadr[model.sensor_objid[rows[n][0]]] for n in outputs], dtype=int)
            self.model = model = _copy_with_sensors_off(model)
        else:
            self._record = "sensordata"
            self._out_idx = np.array([rows[n][1] for n in outputs], dtype=int)
        self._home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME)
        self.measured, self.seed = bool(measured), int(seed)
        self.measurement = MeasurementModel(model, self.seed, channels=outputs)
        self.max_parallel = 256
        self._nthread = nthread if nthread is not None else (os.cpu_count() or 1)
        self._batch: mjbatch.Batch | None = None
        self.reset(1)

    def reset(self, n: int = 1) -> None:
        if n < 1:
            raise ValueError(f"number of copies n = {n} must be >= 1")
        self._n = int(n)
        if n == 1:  # one copy: a plain MjData, cheap per call (closed loops advance one sample at a time)
            self._batch = None
            self._data = mujoco.MjData(self.model)
            if self._home >= 0:
                mujoco.mj_resetDataKeyframe(self.model, self._data, self._home)
            mujoco.mj_forward(self.model, self._data)
        else:
            if self._batch is None or self._batch.nsim != n:
                self._batch = mjbatch.Batch(self.model, nsim=n, nthread=max(1, min(n, self._nthread)))
            self._batch.reset(keyframe=self._home if self._home >= 0 else -1)
        self.measurement.reset()
        self._steps = np.zeros(n, dtype=np.int64)
        self._warnings = self._warning_counts()
        # qpos recorded after a step is the next sample's; sensordata is the step's own (computed before
        # integrating): the qpos path reports the previous row so both read the state at the sample time
        qpos = self._data.qpos[None, :] if n == 1 else np.asarray(self._batch.qpos)
        self._q_prev = qpos[:, self._out_idx].copy() if self._record == "qpos" else None

    def _warning_counts(self) -> np.ndarray:
        if self._batch is None:
            return np.array([int(self._data.warning.number.sum())])
        # (nsim, mjNWARNING, 2) of (lastinfo, number): count the numbers only
        return np.asarray(self._batch.warning)[:, :, 1].sum(axis=1).astype(np.int64)

    @property
    def n(self) -> int:
        return self._n

    def _advance_one(self, u: np.ndarray) -> np.ndarray:
        """One copy on its MjData: readings at each sample time (before the step integrates). A long stretch is
        stepped by the compiled :func:`twin.native_step.play` (MuJoCo's own ``mj_step``, bit-identical to a Python
        loop around ``mujoco.mj_step``, but an engine error ends the process instead of raising, see
        :mod:`twin.native_step`); a short one, or any where the library is not found, from Python."""
        m, d = self.model, self._data
        src = d.qpos if self._record == "qpos" else d.sensordata
        steps = u.shape[0]
        y = np.empty((1, steps, len(self._out_idx)))
        ctrl_idx, out_idx, row = self._ctrl_idx, self._out_idx, y[0]
        qpos_mode = self._record == "qpos"
        if MJ_STEP is not None and steps >= _COMPILED_FROM:
            with compile_status("open-loop kernel", play):
                play(MJ_STEP, m._address, d._address, np.ascontiguousarray(u, dtype=float), ctrl_idx, d.ctrl, src,
                     out_idx, row, qpos_mode)
            return y
        for k in range(steps):
            d.ctrl[ctrl_idx] = u[k]
            if qpos_mode:
                row[k] = src[out_idx]
                mujoco.mj_step(m, d)
            else:
                mujoco.mj_step(m, d)
                row[k] = src[out_idx]
        return y

    def advance(self, current_a: np.ndarray, copies: Sequence[int] | None = None) -> np.ndarray:
        u = np.asarray(current_a, dtype=float)
        ids = np.arange(self.n) if copies is None else np.asarray(copies, dtype=int)
        if u.ndim != 3 or u.shape[0] != len(ids) or u.shape[2] != len(self.inputs):
            raise InputError(f"current must be (copies={len(ids)}, steps, inputs={len(self.inputs)}), got {u.shape}")
        steps = u.shape[1]
        if self._batch is None:
            y = self._advance_one(u[0])
            self._check(y, ids)
            self._steps[ids] += steps
            return self.measurement.block(y, ids, self.n) if self.measured else y
        ctrl = np.zeros((len(ids), steps, self.model.nu))
        ctrl[:, :, self._ctrl_idx] = u
        rec = self._batch.rollout(steps, control=ctrl, record=(self._record,), ids=None if copies is None else ids)
        y = rec[self._record][:, :, self._out_idx]
        if self._q_prev is not None:
            last = y[:, -1].copy()
            y = np.concatenate([self._q_prev[ids][:, None, :], y[:, :-1]], axis=1)
            self._q_prev[ids] = last
        self._check(y, ids)
        self._steps[ids] += steps
        return self.measurement.block(y, ids, self.n) if self.measured else y

    def _check(self, y: np.ndarray, ids: np.ndarray) -> None:
        counts = self._warning_counts()
        warned = counts[ids] - self._warnings[ids]
        self._warnings = counts
        bad = ~np.isfinite(y)
        if bad.any() or warned.any():
            c = int(np.argmax(bad.any(axis=(1, 2)) | (warned > 0)))
            k = int(np.argmax(bad[c].any(axis=1))) if bad[c].any() else 0
            name = self.outputs[int(np.argmax(bad[c, k]))] if bad[c].any() else "MuJoCo warning"
            t = (self._steps[ids[c]] + k) * self.dt
            raise DivergenceError(f"simulation diverged at t = {t:.4f} s (copy {int(ids[c])}): {name}")


def open_loop_rollout(model: mujoco.MjModel, current_a: np.ndarray, axes: str) -> dict[str, np.ndarray]:
    """``current_a`` ``(n, len(axes))`` [A] on the actuation VCAs of ``axes`` from ``home`` (every other
    actuator at zero), in one ``mujoco.batch`` rollout: ``sensordata`` (n, nsensordata), each sample's readings
    as :class:`TwinPlant` gives them, and ``qpos`` (n, nq) after each sample's step. A reading that is not
    finite, or a MuJoCo warning (its data reset on an unstable step), raises :class:`DivergenceError`, as
    :meth:`TwinPlant.advance` does."""
    cur = np.asarray(current_a, dtype=float).reshape(len(current_a), -1)
    home = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME)
    batch = mjbatch.Batch(model, nsim=1, nthread=1)
    batch.reset(keyframe=home)
    ctrl = np.zeros((1, len(cur), model.nu))
    ctrl[0][:, [model.actuator(disturbance(a)).id for a in axes]] = cur
    rec = batch.rollout(len(cur), control=ctrl, record=("sensordata", "qpos"))
    sd, qpos = rec["sensordata"][0], rec["qpos"][0]
    bad = ~(np.isfinite(sd).all(axis=1) & np.isfinite(qpos).all(axis=1))
    if bad.any() or np.asarray(batch.warning)[:, :, 1].any():
        at = f" at t = {int(np.argmax(bad)) * float(model.opt.timestep):.4f} s" if bad.any() else ""
        raise DivergenceError(f"open-loop simulation diverged{at}: "
                              f"{'a reading is not finite' if bad.any() else 'MuJoCo warning'}")
    return {"sensordata": sd, "qpos": qpos}


def _copy_with_sensors_off(model: mujoco.MjModel) -> mujoco.MjModel:
    m = copy.copy(model)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    return m
