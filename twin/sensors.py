"""Measurement models applied on top of MuJoCo's ideal sensors: encoder quantization, accelerometer
noise and the control-loop delay. Seeded; preallocated; no per-step allocation.
"""
from __future__ import annotations

import mujoco
import numpy as np

#: linear encoder resolution (IT3402L, programmed), thesis section 2.1 [m/count]
ENCODER_RESOLUTION_M = 1.25e-6
#: accelerometer noise (PCB 3713F1110G broadband resolution class), white, per sample [m/s^2 RMS]
ACCELEROMETER_NOISE_MPS2 = 0.01
#: loop delay of the FPGA controller: one 10 kHz sample [samples]
LOOP_DELAY_SAMPLES = 1


class MeasurementModel:
    """Turn ``data.sensordata`` into what the testbed's DAQ would read.

    Encoders (``*_pos_*`` sensors) are rounded to ``encoder_resolution_m``; accelerometers get white
    Gaussian noise of ``accel_noise_mps2`` RMS; every reading is delayed by ``delay_samples`` steps.

    Parameters
    ----------
    model : mujoco.MjModel
    seed : int
        Seed of the accelerometer noise; the same seed gives the same readings.
    encoder_resolution_m, accel_noise_mps2 : float
        0 disables quantization / noise.
    delay_samples : int
        Delay in control steps (>= 0).
    """

    def __init__(self, model: mujoco.MjModel, seed: int = 0, *, encoder_resolution_m: float = ENCODER_RESOLUTION_M,
                 accel_noise_mps2: float = ACCELEROMETER_NOISE_MPS2, delay_samples: int = LOOP_DELAY_SAMPLES):
        if encoder_resolution_m < 0 or accel_noise_mps2 < 0 or delay_samples < 0:
            raise ValueError("encoder_resolution_m, accel_noise_mps2 and delay_samples must be >= 0")
        self.n = model.nsensordata
        enc, acc = [], []
        for s in range(model.nsensor):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, s)
            rows = range(model.sensor_adr[s], model.sensor_adr[s] + model.sensor_dim[s])
            if "_pos_" in name:
                enc.extend(rows)
            elif model.sensor_type[s] == mujoco.mjtSensor.mjSENS_ACCELEROMETER:
                acc.extend(rows)
        self.encoder_rows = np.array(enc, dtype=int)
        self.accel_rows = np.array(acc, dtype=int)
        self.resolution = float(encoder_resolution_m)
        self.noise = float(accel_noise_mps2)
        self.delay = int(delay_samples)
        self.seed = seed
        self._buf = np.zeros((self.delay + 1, self.n))
        self._noise = np.zeros(len(self.accel_rows))
        self.reset()

    def reset(self, sensordata: np.ndarray | None = None) -> None:
        """Restart the noise stream and fill the delay line with ``sensordata`` (or zeros)."""
        self._rng = np.random.default_rng(self.seed)
        self._k = 0
        self._buf[:] = 0.0 if sensordata is None else sensordata

    def measure(self, sensordata: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Push this step's ideal readings and return the delayed, quantized, noisy ones (into ``out``)."""
        slot = self._buf[self._k % (self.delay + 1)]
        slot[:] = sensordata
        if self.resolution > 0 and len(self.encoder_rows):
            slot[self.encoder_rows] = np.round(slot[self.encoder_rows] / self.resolution) * self.resolution
        if self.noise > 0 and len(self.accel_rows):
            self._rng.standard_normal(out=self._noise)
            slot[self.accel_rows] += self.noise * self._noise
        self._k += 1
        oldest = self._buf[self._k % (self.delay + 1)]
        if out is None:
            return oldest.copy()
        out[:] = oldest
        return out
