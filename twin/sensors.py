"""What the testbed's DAQ reads of MuJoCo's ideal sensors.

:class:`MeasurementModel` is the one measurement model of the twin: encoders rounded to their count,
accelerometers with white noise, every reading reaching the controller ``delay_samples`` loop samples
late. The plant (:class:`twin.plant.TwinPlant`), the closed loop (:mod:`twin.closed_loop`, with its compiled
kernels :mod:`twin.kernels`) and the Monte Carlo batch all measure through it. :class:`PositionSensor` is the
hand-unit position sensor the closed loop can read through instead of the encoder (ideal, encoder,
quadrant photodiode). Seeded; preallocated; no per-step allocation.
"""
from __future__ import annotations

import mujoco
import numpy as np
from scipy import linalg, signal

from controllers.constants import ACCELEROMETER_NOISE_MPS2, ANALOG_INPUT_BITS, ENCODER_RESOLUTION_M, LOOP_DELAY_SAMPLES
from twin.jit import kernel
from twin.names import is_encoder, readings


@kernel
def quantize(x: float, quantum_m: float) -> float:  # pragma: no cover - compiled
    """One reading rounded to the nearest multiple of ``quantum_m`` [m] (0: exact), as an encoder counts;
    compiled, so the loops' kernels call it too."""
    return np.round(x / quantum_m) * quantum_m if quantum_m > 0.0 else x


def quantize_array(x: np.ndarray, quantum_m: float, out: np.ndarray | None = None) -> np.ndarray:
    """:func:`quantize` of every element of ``x`` (into ``out``, which may be ``x``; no allocation then)."""
    if out is None:
        out = np.empty_like(x)
    if quantum_m > 0.0:
        np.divide(x, quantum_m, out=out)
        out.round(out=out)  # the method: np.round's wrapper costs as much again per call in the Python loop
        out *= quantum_m
    elif out is not x:
        out[...] = x
    return out


class MeasurementModel:
    """Turn ideal readings into what the testbed's DAQ would read.

    Encoders (``*_pos_*`` sensors) are rounded to ``encoder_resolution_m``; accelerometers get white
    Gaussian noise of ``accel_noise_mps2`` RMS; every reading is delayed by ``delay_samples`` steps, the delay
    line starting full of the first reading (:meth:`measure` one sample of ``sensordata`` at a time,
    :meth:`block` whole records of a plant's chosen readings).

    Parameters
    ----------
    model : mujoco.MjModel
    seed : int
        Seed of the accelerometer noise; the same seed gives the same readings.
    encoder_resolution_m, accel_noise_mps2 : float
        0 disables quantization / noise.
    delay_samples : int
        Delay in control steps (>= 0).
    channels : sequence of str, optional
        The readings measured, named as :func:`twin.plant.output_names` names them (default: all of
        ``sensordata``, in its order).
    """

    def __init__(self, model: mujoco.MjModel, seed: int = 0, *, encoder_resolution_m: float = ENCODER_RESOLUTION_M,
                 accel_noise_mps2: float = ACCELEROMETER_NOISE_MPS2, delay_samples: int = LOOP_DELAY_SAMPLES,
                 channels=None):
        if encoder_resolution_m < 0 or accel_noise_mps2 < 0 or delay_samples < 0:
            raise ValueError("encoder_resolution_m, accel_noise_mps2 and delay_samples must be >= 0")
        kinds = _reading_kinds(model)
        names = list(kinds) if channels is None else list(channels)
        unknown = [c for c in names if c not in kinds]
        if unknown:
            raise ValueError(f"scene has no reading {unknown[0]!r}")
        self.channels = tuple(names)
        self.n = len(names)
        self.encoder = np.array([kinds[c] == "encoder" for c in names], dtype=bool)
        self.accel = np.array([kinds[c] == "accelerometer" for c in names], dtype=bool)
        self.encoder_rows = np.flatnonzero(self.encoder)
        self.accel_rows = np.flatnonzero(self.accel)
        self.resolution = float(encoder_resolution_m)
        self.noise = float(accel_noise_mps2)
        self.delay = int(delay_samples)
        self.seed = seed
        self._buf = np.zeros((self.delay + 1, self.n))
        self._noise = np.zeros(len(self.accel_rows))
        self._last = None
        self.reset()

    def reset(self, sensordata: np.ndarray | None = None) -> None:
        """Restart the noise stream and fill the delay line with ``sensordata`` (or zeros)."""
        self._rng = np.random.default_rng(self.seed)
        self._k = 0
        self._buf[:] = 0.0 if sensordata is None else sensordata
        self._last = None

    def accel_noise(self, rng: np.random.Generator, shape) -> np.ndarray:
        """Accelerometer noise of ``shape`` drawn from ``rng`` [m/s^2]."""
        return self.noise * rng.standard_normal(shape)

    def measure(self, sensordata: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Push this step's ideal readings and return the delayed, quantized, noisy ones (into ``out``)."""
        slot = self._buf[self._k % (self.delay + 1)]
        slot[:] = sensordata
        if self.resolution > 0 and len(self.encoder_rows):
            slot[self.encoder_rows] = quantize_array(slot[self.encoder_rows], self.resolution)
        if self.noise > 0 and len(self.accel_rows):
            self._rng.standard_normal(out=self._noise)
            slot[self.accel_rows] += self.noise * self._noise
        self._k += 1
        oldest = self._buf[self._k % (self.delay + 1)]
        if out is None:
            return oldest.copy()
        out[:] = oldest
        return out

    def block(self, y: np.ndarray, ids: np.ndarray, n_copies: int) -> np.ndarray:
        """Readings ``y`` ``(copies, steps, channels)`` of the copies ``ids`` of ``n_copies`` as the DAQ gives
        them: quantized, noisy (one stream per model, drawn in call order), ``delay_samples`` late per copy;
        each copy's delay line starts full of its first reading."""
        y = y.copy()
        if self.resolution > 0 and len(self.encoder_rows):
            y[:, :, self.encoder] = quantize_array(y[:, :, self.encoder], self.resolution)
        if self.accel.any():
            y[:, :, self.accel] += self.accel_noise(self._rng, (y.shape[0], y.shape[1], int(self.accel.sum())))
        d = self.delay
        if d == 0:
            return y
        if self._last is None:  # the delay line starts full of the first reading
            first = y[:1, 0] if len(ids) < n_copies else y[:, 0]
            self._last = np.repeat(np.repeat(first[:, None, :], d, axis=1), n_copies // len(first), axis=0)
        out = np.concatenate([self._last[ids], y[:, :-d]], axis=1)[:, :y.shape[1]]
        self._last[ids] = np.concatenate([self._last[ids], y], axis=1)[:, -d:]
        return out


def _reading_kinds(model: mujoco.MjModel) -> dict[str, str]:
    """Every reading of ``model`` (:func:`twin.names.readings`) -> ``encoder``, ``accelerometer`` or ``other``."""
    out = {}
    for name, (s, _) in readings(model).items():
        out[name] = ("encoder" if is_encoder(name) else
                     "accelerometer" if model.sensor_type[s] == mujoco.mjtSensor.mjSENS_ACCELEROMETER else "other")
    return out


#: linear range assumed for the quadrant photodiode [m]: +-1 mm about the null, the hand unit's open-loop
#: excursion (<= 0.87 mm open loop, thesis section 4.2) with margin; see :class:`PositionSensor`
QPD_RANGE_M = 1.0e-3
#: ADC resolution of the photodiode channel: the testbed's analog input module (NI 9205, thesis Table 2.2)
QPD_ADC_BITS = ANALOG_INPUT_BITS
#: the largest front-end corner per step, ``2 pi bandwidth dt`` [rad]: the exact noise model holds exp(+-500)
#: (exp overflows past 709)
MAX_CORNER_STEPS = 500.0


class PositionSensor:
    """A position measurement as the controller receives it (before the loop's one-sample delay).

    The reading of a true position ``x(t)`` [m] is ``Q(H[x + w])``: ``H`` an analog Butterworth low-pass
    of ``order`` and -3 dB corner ``bandwidth_hz`` (the detector's front end and anti-aliasing filter;
    ``inf`` = none), ``w`` white noise of one-sided density ``noise_density_m_rthz`` [m/sqrt(Hz)] entering
    before the filter (photocurrent and amplifier noise are band-limited by the same front end, so the
    reading's noise RMS is ``density * sqrt(NEB)``, :meth:`noise_equivalent_bandwidth_hz`), and ``Q``
    rounding to ``quantum_m`` (an encoder's count, an ADC's LSB; 0 = none). The constructors:

    - :meth:`ideal`: the true position.
    - :meth:`encoder`: the testbed's IT3402L linear encoder, rounding to 1.25 um per count (thesis
      section 2.1), no noise, no filter. Quantization is the only error: bounded by q/2 and, for a
      position that moves across many counts, uniform with RMS q/sqrt(12) (0.36 um). Spread over the
      sampled band 0..fs/2 at 10 kHz that RMS is a density of q/sqrt(6 fs) = 5.1 nm/sqrt(Hz).
    - :meth:`quadrant_photodiode`: the sensor of the thesis' future work 3 and appendix C (Thorlabs
      PDQ80A quadrant detector with a laser across the testbed-hand unit gap). Assumptions, stated
      because they are not measured: (1) the detector is calibrated and linear over ``range_m`` = +-1 mm
      (a quadrant cell is linear over roughly the spot radius: a Gaussian spot of 1/e^2 radius w gives a
      normalized difference erf(sqrt(2) x / w), slope sqrt(8/pi)/w; a spot of a few mm on the 7.8 mm
      cell is needed, and the erf curvature is taken as calibrated out); the model does not clip, the
      study checks the motion stays inside the range; (2) noise is white: the shot-noise floor is
      ``w sqrt(pi/8) sqrt(2 e / I)`` = 0.025 nm/sqrt(Hz) for w = 1.5 mm and I = 0.45 mA (1 mW at
      0.45 A/W), far below what limits a real mount (amplifier and ADC noise: ~20 nm RMS for ~200 uV
      RMS on a +-10 V span mapped to +-1 mm, i.e. ~0.3 nm/sqrt(Hz) over 5 kHz; laser pointing and air
      turbulence over the beam path: tens of nm and more), so the density is a parameter, 1-100
      nm/sqrt(Hz) in the study; (3) the bandwidth is set by the front end ahead of the 10 kHz sampling
      (the detector head itself is faster), 1-5 kHz in the study; (4) the ADC is the 16-bit NI 9205 over
      the +-1 mm span: LSB 2 mm / 2^16 = 30.5 nm.

    Discrete form at the loop step ``dt``: the signal path is ``H`` discretized with a first-order hold
    (exact for a position that is piecewise linear between samples, valid up to and beyond fs/2), the
    noise path is the exact sampled process (Van Loan discretization of the filtered white noise, started
    stationary), drawn once per run as an array from ``seed``: the same seed gives the same readings.

    Parameters
    ----------
    name : str
    quantum_m : float
        Rounding step [m] (>= 0).
    noise_density_m_rthz : float
        One-sided white-noise density [m/sqrt(Hz)] (>= 0; > 0 needs a finite bandwidth).
    bandwidth_hz : float
        -3 dB corner of the Butterworth front end [Hz] (> 0, ``inf`` = none).
    order : int
        1 or 2.
    range_m : float
        Linear range [m] (informative: the reading is not clipped).
    seed : int
    """

    def __init__(self, name: str = "ideal", *, quantum_m: float = 0.0, noise_density_m_rthz: float = 0.0,
                 bandwidth_hz: float = np.inf, order: int = 1, range_m: float = np.inf, seed: int = 0):
        checks = [(quantum_m, "quantum_m", ">= 0", lambda v: np.isfinite(v) and v >= 0),
                  (noise_density_m_rthz, "noise_density_m_rthz", ">= 0", lambda v: np.isfinite(v) and v >= 0),
                  (bandwidth_hz, "bandwidth_hz", "> 0", lambda v: not np.isnan(v) and v > 0),
                  (range_m, "range_m", "> 0", lambda v: not np.isnan(v) and v > 0)]
        for value, field, rule, ok in checks:
            if not isinstance(value, (int, float, np.floating, np.integer)) or not ok(float(value)):
                raise ValueError(f"sensor {name!r}: {field} = {value!r} must be {rule}")
        if order not in (1, 2):
            raise ValueError(f"sensor {name!r}: order = {order!r} must be 1 or 2")
        if noise_density_m_rthz > 0 and not np.isfinite(bandwidth_hz):
            raise ValueError(f"sensor {name!r}: noise_density_m_rthz > 0 needs a finite bandwidth_hz (white noise "
                             "of unlimited bandwidth has no finite RMS)")
        self.name = str(name)
        self.quantum_m = float(quantum_m)
        self.noise_density_m_rthz = float(noise_density_m_rthz)
        self.bandwidth_hz = float(bandwidth_hz)
        self.order = int(order)
        self.range_m = float(range_m)
        self.seed = int(seed)

    def __repr__(self) -> str:
        return (f"PositionSensor({self.name!r}, quantum_m={self.quantum_m:g}, noise_density_m_rthz="
                f"{self.noise_density_m_rthz:g}, bandwidth_hz={self.bandwidth_hz:g}, order={self.order}, "
                f"seed={self.seed})")

    @classmethod
    def ideal(cls) -> "PositionSensor":
        return cls("ideal")

    @classmethod
    def encoder(cls, resolution_m: float = ENCODER_RESOLUTION_M, name: str | None = None) -> "PositionSensor":
        return cls(name or f"encoder {resolution_m * 1e6:g} um", quantum_m=resolution_m)

    @classmethod
    def quadrant_photodiode(cls, noise_density_m_rthz: float, bandwidth_hz: float, *, order: int = 1,
                            range_m: float = QPD_RANGE_M, adc_bits: int | None = QPD_ADC_BITS, seed: int = 0,
                            name: str | None = None) -> "PositionSensor":
        """The photodiode (class docstring): ``adc_bits`` over ``2 range_m`` sets the quantum (None: no ADC)."""
        if adc_bits is not None and (not isinstance(adc_bits, (int, np.integer)) or not 1 <= adc_bits <= 32):
            raise ValueError(f"quadrant photodiode: adc_bits = {adc_bits!r} must be an integer 1..32 or None")
        q = 0.0 if adc_bits is None else 2.0 * range_m / 2 ** int(adc_bits)
        label = name or (f"QPD {noise_density_m_rthz * 1e9:g} nm/rtHz, {bandwidth_hz / 1e3:g} kHz"
                         + ("" if order == 1 else f" (order {order})"))
        return cls(label, quantum_m=q, noise_density_m_rthz=noise_density_m_rthz, bandwidth_hz=bandwidth_hz,
                   order=order, range_m=range_m, seed=seed)

    @property
    def filtered(self) -> bool:
        return bool(np.isfinite(self.bandwidth_hz))

    def analog_ss(self):
        """The front end ``H`` as continuous state space ``(A, B, C, D)`` (unit DC gain), or None."""
        if not self.filtered:
            return None
        z, p, k = signal.butter(self.order, 2 * np.pi * self.bandwidth_hz, analog=True, output="zpk")
        return signal.zpk2ss(z, p, k)

    def noise_equivalent_bandwidth_hz(self) -> float:
        """``int_0^inf |H(j 2 pi f)|^2 df`` [Hz]: ``f_c (pi / 2n) / sin(pi / 2n)`` for an order-n
        Butterworth (pi/2 f_c first order, 1.11 f_c second order)."""
        if not self.filtered:
            return np.inf
        x = np.pi / (2 * self.order)
        return float(self.bandwidth_hz * x / np.sin(x))

    def noise_rms_m(self) -> float:
        """RMS of the reading's noise, ``density * sqrt(NEB)`` [m] (quantization not included)."""
        return 0.0 if self.noise_density_m_rthz == 0 else float(self.noise_density_m_rthz
                                                                 * np.sqrt(self.noise_equivalent_bandwidth_hz()))

    def sos(self, dt: float) -> np.ndarray:
        """Signal path of ``H`` at step ``dt`` [s] (first-order hold) as second-order sections ``(ns, 6)``
        (none without a filter)."""
        if not self.filtered:
            return np.zeros((0, 6))
        self._check_step(dt)
        a, b, c, d = self.analog_ss()
        ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="foh")
        z, p, k = signal.ss2zpk(ad, bd, cd, dd)
        return np.ascontiguousarray(signal.zpk2sos(z, p, k))

    def _check_step(self, dt: float) -> None:
        """Refuse (ValueError) a step ``dt`` [s] that is not > 0, or one the front end's corner outruns so far that
        its sampled model under- or overflows: ``2 pi bandwidth dt`` above :data:`MAX_CORNER_STEPS` (at the loop's
        1e-4 s, a corner past ~0.8 MHz)."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"sensor {self.name!r}: dt = {dt!r} s must be > 0")
        if 2 * np.pi * self.bandwidth_hz * dt > MAX_CORNER_STEPS:
            raise ValueError(f"sensor {self.name!r}: a front-end corner of {self.bandwidth_hz:g} Hz is more than "
                             f"{MAX_CORNER_STEPS / (2 * np.pi * dt):.3g} Hz at a {dt:g} s step, where its sampled model "
                             f"no longer holds in floating point (and a reading that fast is white noise to the loop)")

    def _noise_model(self, dt: float):
        """The sampled noise process ``s[k+1] = Ad s[k] + v[k]``, ``v ~ N(0, Qd)``, reading ``c s``: exact
        (Van Loan) for white noise through ``H`` between samples; ``P`` its stationary covariance."""
        self._check_step(dt)
        a, b, c, _ = self.analog_ss()
        m = len(a)
        s0 = self.noise_density_m_rthz ** 2 / 2.0  # two-sided PSD of w [m^2/Hz]
        van_loan = linalg.expm(np.block([[-a, s0 * b @ b.T], [np.zeros((m, m)), a.T]]) * dt)
        ad = van_loan[m:, m:].T
        qd = ad @ van_loan[:m, m:]
        qd = 0.5 * (qd + qd.T)
        return ad, qd, c[0], linalg.solve_discrete_lyapunov(ad, qd)

    def noise(self, n: int, channels: int, dt: float) -> np.ndarray:
        """``(n, channels)`` samples of the filtered noise ``H[w]`` at step ``dt`` [m], independent per
        channel, stationary from the first sample, from ``seed`` (zeros without noise)."""
        out = np.zeros((int(n), int(channels)))
        if self.noise_density_m_rthz == 0 or n == 0:
            return out
        ad, qd, row, p_inf = self._noise_model(dt)
        m = len(ad)
        rng = np.random.default_rng(self.seed)
        s0 = linalg.cholesky(p_inf, lower=True) @ rng.standard_normal((m, channels))  # stationary start
        drive = np.einsum("ij,kjc->kic", linalg.cholesky(qd, lower=True), rng.standard_normal((n, m, channels)))
        # s[k] = Ad s[k-1] + v[k-1] in Ad's modes (distinct eigenvalues for a Butterworth), one lfilter each
        lam, vec = np.linalg.eig(ad)
        inv = np.linalg.inv(vec)
        modes = np.einsum("ij,kjc->kic", inv, np.concatenate([s0[None], drive[:-1]]))
        for j in range(m):
            modes[:, j] = signal.lfilter([1.0], [1.0, -lam[j]], modes[:, j], axis=0)
        out[:] = np.real(np.einsum("j,kjc->kc", row @ vec, modes))
        return out

    def error_psd(self, f_hz: np.ndarray, dt: float) -> np.ndarray:
        """One-sided PSD of the reading's error at step ``dt`` [m^2/Hz], ``0 <= f_hz <= 1/(2 dt)``: the
        sampled noise process exactly (its integral over 0..fs/2 is ``noise_rms_m()**2``), plus the rounding
        as white noise of variance q^2/12 spread over 0..fs/2 (the additive model, fair when the position
        crosses many counts between samples; the filter's lag on the signal is not an error counted here)."""
        f = np.asarray(f_hz, dtype=float)
        psd = np.full(f.shape, self.quantum_m ** 2 / 12.0 * 2.0 * dt)
        if self.noise_density_m_rthz > 0:
            ad, qd, row, _ = self._noise_model(dt)
            z = np.exp(2j * np.pi * f.ravel() * dt)
            # h(z) = c (zI - Ad)^-1, one batched solve: (zI - Ad)^T h^T = c^T
            h = np.linalg.solve(z[:, None, None] * np.eye(len(ad)) - ad.T[None], np.broadcast_to(row[:, None], (len(z), len(ad), 1)))[..., 0]
            psd += 2.0 * dt * np.real(np.einsum("fi,ij,fj->f", h, qd, h.conj())).reshape(f.shape)
        return psd

    def measure(self, x_m: np.ndarray, dt: float) -> np.ndarray:
        """Readings of the true positions ``x_m`` ``(n, channels)`` [m] sampled at ``dt`` from rest: what
        the closed loop computes sample by sample, for a whole record at once."""
        x = np.asarray(x_m, dtype=float)
        y = x.reshape(len(x), -1).copy()
        sos = self.sos(dt)
        if len(sos):
            y = signal.sosfilt(sos, y, axis=0)
        if self.noise_density_m_rthz > 0:
            y = y + self.noise(len(y), y.shape[1], dt)
        if self.quantum_m > 0:
            y = np.round(y / self.quantum_m) * self.quantum_m
        return y.reshape(x.shape)
