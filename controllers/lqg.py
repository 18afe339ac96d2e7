"""LQG with disturbance states: a Kalman filter that estimates the FOUP's motion (thesis future work 5)
from the sensors a fab allows, and the LQ-optimal coil currents for the FOUP's acceleration.

The design model (:class:`DiscretePlant`, all axes together: on a two-axis scene the axes are coupled
through the hand unit's rotations and the cables, and designing them one by one ignores that the other
axis' current excites modes each axis' filter carries -- measured: each axis alone stable on the twin's
linearization, both together unstable at 1.9 kHz) gets one disturbance state per axis, a first-order
Gauss-Markov process (``d' = e^{-w_d dt} d + w``, corner ``disturbance_hz``, white ``w``).

- Measurements (no sensor on the FOUP): hand-unit encoders ``x_hu`` and moving-mass encoders ``stroke``
  (1.25 um counts: white noise of q^2/12), hand-unit accelerometer ``a_hu`` (white, ``accel_noise_mps2``,
  through a low-pass that is part of the design model). Every reading arrives one sample late: the filter
  is the predictor form (:func:`control.dlqe`), which uses the reading of step k-1 to predict the state at
  k -- exactly the delay the loop has.
- Cost per sample: ``sum over axes of a_FOUP^2 + (stroke / stroke_scale_m)^2 + (v_mm / velocity_scale_mps)^2
  + (i / current_scale_a)^2`` (:func:`control.dlqr`, the FOUP acceleration through the state and the
  currents). The disturbance states are uncontrollable but stable, so the optimal gain on them is the
  optimal feed-forward of the estimated disturbance: a disturbance observer, weighed against the stroke.
- The command goes through the stroke governor (:class:`controllers.stroke.StrokeGovernor`, with the magnet's
  velocity from its encoder) and the coil's current limit; the filter is told the currents actually applied.
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy import signal
from scipy.linalg import block_diag, expm

from controllers.constants import (
    CONTROL_FORCE_CONSTANT_N_PER_A,
    CONTROL_MOVING_MASS_KG,
    CONTROL_PEAK_FORCE_N,
    CONTROL_STROKE_M,
    ENCODER_RESOLUTION_M,
)
from controllers.lumped_model import LumpedParameters, lumped_ss
from controllers.stroke import AuthorityGain, AuthoritySettings, GovernorSettings, StrokeGovernor

#: the 1.25 um encoder's rounding as white noise [m RMS]
ENCODER_NOISE_M = ENCODER_RESOLUTION_M / np.sqrt(12.0)

#: output rows of a :class:`DiscretePlant`, each one per axis, in this order
OUTPUTS = ("x_hu", "stroke", "a_hu", "a_foup", "v_mm")


@dataclass(frozen=True)
class LQGWeights:
    """Design knobs (SI).

    Attributes
    ----------
    stroke_scale_m, velocity_scale_mps, current_scale_a : float
        Stroke, magnet velocity and coil current that cost as much as 1 m/s^2 of FOUP acceleration.
    disturbance_hz : float
        Corner of the disturbance-force model [Hz] (its centre, with ``disturbance_zeta``).
    disturbance_zeta : float
        0: the disturbance is a first-order Gauss-Markov process (low-pass, has a DC part). > 0: a
        band-pass process ``2 zeta w s / (s^2 + 2 zeta w s + w^2)`` centred at ``disturbance_hz`` -- an OHT's
        vibration has no DC part, and a model with one tells the LQR that cancelling it costs unbounded
        stroke, so it backs off everywhere.
    disturbance_rate_n : float
        Intensity of the disturbance model's drive [N/sqrt(s)]: how fast the filter believes the force
        can change (larger: faster estimate, more noise). Measured on the twin: at 1000 the disturbance
        estimate itself is noise (the FOUP estimate stays good, the plant filters it), at 10 it follows the
        real force (correlation 0.98, ~1 ms late).
    accel_noise_mps2, encoder_noise_m : float
        Measurement noise the filter assumes [RMS per sample].
    accel_filter_hz : float
        Corner of the second-order Butterworth low-pass on the accelerometer reading [Hz], part of the
        design model. On the twin's own model (``twin.design.lqg_plant``) it only limits the noise's band. On the
        lumped model it must be low (~100 Hz), and even then the loop is not robust: the lumped hand unit
        is rigid with the actuation VCA's moving part, the twin's (and the testbed's) is joined to it by the
        ~730 Hz stinger, so the current's instantaneous effect on the hand unit's acceleration is 60 %
        larger than the lumped model says (6.8 N/A on 5.9 kg, not on 9.5 kg) -- measured unstable on the
        twin's linearization with a fast filter.

    The defaults were picked by a 14-point random scan on the synthetic reference seed 0
    (docs/foup_xy_advanced.md, "The LQG with a Kalman filter"): they are the best of that scan, not a tuned
    optimum.
    """

    stroke_scale_m: float = 0.006
    velocity_scale_mps: float = 3.0
    current_scale_a: float = 10.0
    disturbance_hz: float = 9.0
    disturbance_rate_n: float = 1000.0
    accel_noise_mps2: float = 0.01
    encoder_noise_m: float = ENCODER_NOISE_M
    accel_filter_hz: float = 1000.0
    disturbance_zeta: float = 1.0

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (np.isfinite(v) and (v > 0 or (name == "disturbance_zeta" and v == 0))):
                raise ValueError(f"LQG weight {name} = {v!r} must be > 0")


@dataclass(frozen=True)
class DiscretePlant:
    """The plant at the loop step, as the LQG is designed on it (``m`` axes).

    ``x' = A x + Bu i + Bd d``; ``y = C x + Du i + Dd d``, rows :data:`OUTPUTS` x axes (quantity major:
    ``x_hu`` of every axis, then ``stroke``, ...; m, m, m/s^2, m/s^2, m/s of the magnet relative to the hand
    unit); ``i`` the coil currents [A], ``d`` the disturbances in their own unit, ``d_per_newton`` of it per
    newton on the hand unit.
    """

    A: np.ndarray
    Bu: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    Du: np.ndarray
    Dd: np.ndarray
    dt: float
    d_per_newton: float = 1.0

    @property
    def n_axes(self) -> int:
        return self.Bu.shape[1]

    def rows(self, quantity: str) -> slice:
        k = OUTPUTS.index(quantity)
        return slice(k * self.n_axes, (k + 1) * self.n_axes)


def lumped_plant(params: list[LumpedParameters], dt: float,
                 force_per_amp: float = CONTROL_FORCE_CONSTANT_N_PER_A) -> DiscretePlant:
    """The lumped Figure 3-1 model of each axis (uncoupled) sampled by ZOH; ``d`` = force on the hand unit [N]."""
    As, Bus, Bds, Cs, Dus, Dds = [], [], [], [], [], []
    for p in params:
        if p.M3 <= 0:
            raise ValueError("the LQG needs a FOUP in the model (it weighs the FOUP's acceleration)")
        sys = lumped_ss(p)
        A0, B0, C0, D0 = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
        n = A0.shape[0]
        nq = n // 2
        v_mm = np.zeros((1, n))
        v_mm[0, nq + nq - 1], v_mm[0, nq] = 1.0, -1.0  # qdot_mm - qdot_1
        sysd = control.sample_system(control.ss(A0, B0, np.vstack([C0, v_mm]), np.vstack([D0, np.zeros((1, 2))])),
                                     dt, method="zoh")
        Ad, Bd, Cd, Dd = (np.asarray(m) for m in (sysd.A, sysd.B, sysd.C, sysd.D))
        As.append(Ad)
        Bus.append(Bd[:, [1]] * force_per_amp)
        Bds.append(Bd[:, [0]])
        Cs.append(Cd)
        Dus.append(Dd[:, [1]] * force_per_amp)
        Dds.append(Dd[:, [0]])
    m = len(params)
    # block-diagonal over axes, then the output rows reordered quantity-major
    order = [a * len(OUTPUTS) + k for k in range(len(OUTPUTS)) for a in range(m)]
    return DiscretePlant(block_diag(*As), block_diag(*Bus), block_diag(*Bds), block_diag(*Cs)[order],
                         block_diag(*Dus)[order], block_diag(*Dds)[order], float(dt))


def accel_filter(f_hz: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The accelerometer's low-pass as discrete state space ``(Af, bf, cf, df)`` (Butterworth, order 2, by
    Tustin; unit DC gain): ``y = cf xf + df a``, ``xf' = Af xf + bf a``."""
    if not 0 < f_hz < 0.5 / dt:
        raise ValueError(f"accelerometer filter corner {f_hz} Hz must be in (0, Nyquist)")
    z, p, k = signal.butter(2, 2 * np.pi * f_hz, analog=True, output="zpk")
    a, b, c, d = signal.zpk2ss(z, p, k)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt, method="bilinear")
    return ad, bd[:, 0], cd[0], float(dd[0, 0])


def disturbance_model(weights: LQGWeights, dt: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One axis' disturbance process ``(a, b, c)``: ``z' = a z + b w``, ``d = c z``, continuous if ``dt`` is
    None, else ``a`` as its transition over ``dt`` (``b`` stays the drive direction; the design scales the
    white drive ``w`` by its intensity x dt per sample)."""
    w = 2 * np.pi * weights.disturbance_hz
    if weights.disturbance_zeta == 0:
        a, b, c = np.array([[-w]]), np.array([1.0]), np.array([1.0])
    else:
        z = weights.disturbance_zeta
        a, b, c = np.array([[0.0, 1.0], [-w * w, -2 * z * w]]), np.array([0.0, 1.0]), np.array([0.0, 2 * z])
    return (a, b, c) if dt is None else (expm(a * dt), b, c)


@dataclass(frozen=True)
class LQGDesign:
    """The discrete LQG: ``xh' = F xh + G i + L y``, ``i = -K xh``, ``y = [x_hu, stroke, a_f]`` (filtered
    acceleration, axes within each), plus the design model ``(A, B, C, D)`` for analysis."""

    F: np.ndarray
    G: np.ndarray
    L: np.ndarray
    K: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    foup_acc_rows: np.ndarray  # the filter's FOUP acceleration: foup_acc_rows @ xh + foup_acc_d @ i
    foup_acc_d: np.ndarray
    magnet_velocity_rows: np.ndarray
    accel_filter: tuple  # (Af, bf, cf, df) of :func:`accel_filter`, one per axis, run on the raw reading
    dt: float
    weights: LQGWeights

    @property
    def n_axes(self) -> int:
        return self.K.shape[0]

    def controller_ss(self) -> control.StateSpace:
        """The controller's linear law as a discrete ``control.StateSpace`` (sample period ``dt`` [s]), from the
        raw readings to the coil currents, as :class:`LQGController` runs it without its stroke governor, limit
        and authority gain: inputs ``x_hu_<k>``, ``stroke_<k>`` [m] (magnet encoder minus its rest) and
        ``a_hu_<k>`` [m/s^2] (before the accelerometer filter) for each axis k, outputs ``i_<k>`` [A].

        State ``[xh, xf]``: the predictor's estimate after its update and the accelerometer filters. With the
        applied current ``-K xh``, ``xh' = (F - G K) xh + L y`` and ``i = -K xh'``: the reading of a sample
        reaches that sample's current (a direct term), as in the controller."""
        m = self.n_axes
        Af, bf, cf, df = self.accel_filter
        Afb, bfb, cfb = block_diag(*[Af] * m), block_diag(*[bf[:, None]] * m), block_diag(*[cf[None, :]] * m)
        n, nf = self.F.shape[0], Afb.shape[0]
        L12, La = self.L[:, :2 * m], self.L[:, 2 * m:]
        top = np.hstack([self.F - self.G @ self.K, La @ cfb])
        top_in = np.hstack([L12, La * df])
        A = np.vstack([top, np.hstack([np.zeros((nf, n)), Afb])])
        B = np.vstack([top_in, np.hstack([np.zeros((nf, 2 * m)), bfb])])
        C, D = -self.K @ top, -self.K @ top_in
        k = range(m)
        inputs = [f"x_hu_{i}" for i in k] + [f"stroke_{i}" for i in k] + [f"a_hu_{i}" for i in k]
        return control.ss(A, B, C, D, self.dt, inputs=inputs, outputs=[f"i_{i}" for i in k], name="lqg")


def design(plant: DiscretePlant, weights: LQGWeights = LQGWeights()) -> LQGDesign:
    """Kalman predictor + LQR (module docstring) on ``plant``; design state ``[x, d, xf]``: the plant, the
    disturbances, the accelerometer filters (run on the sampled reading)."""
    P, dt, m = plant, plant.dt, plant.n_axes
    Af, bf, cf, df = accel_filter(weights.accel_filter_hz, dt)
    n_p, n_f = P.A.shape[0], len(Af)
    Ads, bds, cds = disturbance_model(weights, dt)
    nd = len(Ads)
    Adb, cdb = block_diag(*[Ads] * m), block_diag(*[cds[None, :]] * m)
    A1 = np.block([[P.A, P.Bd @ cdb], [np.zeros((m * nd, n_p)), Adb]])
    B1 = np.vstack([P.Bu, np.zeros((m * nd, m))])
    C1 = np.hstack([P.C, P.Dd @ cdb])
    D1 = P.Du.copy()
    acc = P.rows("a_hu")
    Afb, bfb = block_diag(*[Af] * m), block_diag(*[bf[:, None]] * m)
    cfb = block_diag(*[cf[None, :]] * m)
    Ad = np.block([[A1, np.zeros((n_p + m * nd, m * n_f))], [bfb @ C1[acc], Afb]])
    Bd = np.vstack([B1, bfb @ D1[acc]])
    Cd = np.hstack([C1, np.zeros((len(C1), m * n_f))])
    Dd = D1.copy()
    Cd[acc] = np.hstack([df * C1[acc], cfb])  # the filtered accelerations replace the raw ones
    Dd[acc] = df * D1[acc]
    nx = Ad.shape[0]
    zr = np.r_[P.rows("a_foup"), P.rows("stroke"), P.rows("v_mm")]
    Wz = np.diag(np.repeat([1.0, weights.stroke_scale_m ** -2, weights.velocity_scale_mps ** -2], m))
    Cz, Dz = Cd[zr], Dd[zr]
    Q = Cz.T @ Wz @ Cz
    R = Dz.T @ Wz @ Dz + np.eye(m) * weights.current_scale_a ** -2
    K, _, _ = control.dlqr(Ad, Bd, 0.5 * (Q + Q.T), 0.5 * (R + R.T), Cz.T @ Wz @ Dz)
    # process noise: the disturbance drives only (the model's own parameters are taken as known)
    G = np.zeros((nx, m))
    G[n_p:n_p + m * nd] = block_diag(*[bds[:, None]] * m)
    QN = np.eye(m) * (weights.disturbance_rate_n * P.d_per_newton) ** 2 * dt
    meas = np.r_[P.rows("x_hu"), P.rows("stroke"), acc]
    Cm, Dm = Cd[meas], Dd[meas]
    RN = np.diag(np.repeat([weights.encoder_noise_m ** 2, weights.encoder_noise_m ** 2,
                            weights.accel_noise_mps2 ** 2], m))
    L, _, _ = control.dlqe(Ad, G, Cm, QN, RN)
    K, L = np.asarray(K), np.asarray(L)
    return LQGDesign(F=Ad - L @ Cm, G=Bd - L @ Dm, L=L, K=K, A=Ad, B=Bd, C=Cm, D=Dm,
                     foup_acc_rows=Cd[P.rows("a_foup")], foup_acc_d=Dd[P.rows("a_foup")],
                     magnet_velocity_rows=Cd[P.rows("v_mm")], accel_filter=(Af, bf, cf, df), dt=float(dt),
                     weights=weights)


class LQGController:
    """An :class:`LQGDesign` behind the twin's controller interface (batch axis first).

    ``step(x_hu, x_mm, a_hu)`` [m, m, m/s^2] (``reads_acceleration``) -> coil currents [A]. The filter's FOUP
    acceleration estimate of the last step is kept in :attr:`foup_acc_estimate` (batch, axes) [m/s^2]. The
    stroke governor reads the magnet's velocity off its encoder (a difference through a ``derivative_hz``
    low-pass, as the DOBC does), not off the filter: a filter whose model is left behind by saturation can
    think a magnet moves inwards as it creeps into its stop (measured under a 10 A step).

    ``magnet_rest_m`` is where the design's zero of each magnet sits on its encoder [m]: the linear model is
    one of deviations from the pose it was linearized at, and a magnet resting off centre there (``foup_xy``'s
    home: -96 um) read as a deviation is a stroke error the LQG would kick at 4 A from the first sample (measured:
    0.37 m/s^2 at the FOUP with no disturbance at all). The governor and the authority gain read the encoder as
    it is: the end stops do not move.

    With ``centring`` given (and ``authority`` not None), the authority gain of :mod:`controllers.stroke` backs
    the LQG off while its magnet runs out of stroke: the command is ``kappa * (lqg - centring) + centring``, the
    centring a PD on the encoder, ``-(kp x_mm + kd v_mm)``, with ``centring = (kp [A/m], kd [A s/m])``.
    """

    reads_acceleration = True

    def __init__(self, design: LQGDesign, *, stroke_m: float = CONTROL_STROKE_M,
                 current_limit_a: float = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A,
                 moving_mass_kg: float = CONTROL_MOVING_MASS_KG, force_per_amp: float = CONTROL_FORCE_CONSTANT_N_PER_A,
                 governor: GovernorSettings = GovernorSettings(), derivative_hz: float = 100.0,
                 centring: tuple[float, float] | None = None,
                 authority: AuthoritySettings | None = AuthoritySettings(),
                 magnet_rest_m=0.0):
        if not 0 < derivative_hz < 0.5 / design.dt:
            raise ValueError(f"derivative corner {derivative_hz} Hz must be in (0, Nyquist)")
        self.alpha = float(np.exp(-2 * np.pi * derivative_hz * design.dt))  # encoder-velocity low-pass pole
        self.design = design
        self.n_axes = design.n_axes
        self.dt = design.dt
        self.stroke, self.limit = float(stroke_m), float(current_limit_a)
        self.governor = StrokeGovernor(self.dt, stroke_m=stroke_m, moving_mass_kg=moving_mass_kg,
                                       force_per_amp=force_per_amp, limit_a=current_limit_a, settings=governor)
        if centring is not None and not all(np.isfinite(g) and g >= 0 for g in centring):
            raise ValueError(f"LQG centring gains {centring!r} must be finite and >= 0")
        self.centring = None if centring is None else (float(centring[0]), float(centring[1]))
        rest = np.broadcast_to(np.asarray(magnet_rest_m, dtype=float), (design.n_axes,))
        if not np.all(np.isfinite(rest)) or np.any(np.abs(rest) >= stroke_m):
            raise ValueError(f"LQG magnet_rest_m {magnet_rest_m!r} must be finite and within the stroke {stroke_m} m")
        self.magnet_rest_m = rest.copy()
        self.authority = None if (centring is None or authority is None) else AuthorityGain(
            self.dt, self.governor, authority)
        Af, bf, cf, df = design.accel_filter
        self._Af_T, self._bf, self._cf, self._df = Af.T.copy(), bf, cf, df
        self._F_T, self._G_T, self._L_T = design.F.T.copy(), design.G.T.copy(), design.L.T.copy()
        self._K_T = design.K.T.copy()
        self.reset(1)

    def record(self, n: int) -> None:
        """Keep the FOUP-acceleration estimate of the next ``n`` steps (batch 0) in :attr:`estimate_log`
        (preallocated; row k = the estimate made at step k, of the state after step k - 1)."""
        self.estimate_log = np.zeros((int(n), self.n_axes))

    def reset(self, batch: int = 1) -> None:
        m, nf = self.n_axes, len(self._bf)
        self._k = 0
        self.xh = np.zeros((batch, self._F_T.shape[0]))
        self._next = np.zeros_like(self.xh)
        self.xf = np.zeros((batch, m, nf))
        self._y = np.zeros((batch, 3 * m))
        self.u_prev = np.zeros((batch, m))
        self.v_mm = np.zeros((batch, m))  # the filter's magnet velocity [m/s]
        self.last_mm = np.zeros((batch, m))
        self.vel_mm = np.zeros((batch, m))  # the encoder's, low-passed [m/s]
        self._fresh = True  # the first reading starts the velocity filter
        self.foup_acc_estimate = np.zeros((batch, m))
        self._cmd = np.zeros((batch, m))
        self.governor.reset(batch, m)
        if self.authority is not None:
            self.authority.reset(batch, m)

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray, a_hu: np.ndarray) -> np.ndarray:
        m, y = self.n_axes, self._y
        y[:, :m] = x_hu
        np.subtract(x_mm, self.magnet_rest_m, out=y[:, m:2 * m])
        y[:, 2 * m:] = self.xf @ self._cf + self._df * a_hu
        self.xf[...] = self.xf @ self._Af_T + a_hu[..., None] * self._bf
        # predict this sample's state from last sample's reading and applied currents
        np.matmul(self.xh, self._F_T, out=self._next)
        self._next += self.u_prev @ self._G_T
        self._next += y @ self._L_T
        self.xh, self._next = self._next, self.xh
        np.matmul(self.xh, -self._K_T, out=self._cmd)
        self.v_mm[...] = self.xh @ self.design.magnet_velocity_rows.T
        self.foup_acc_estimate[...] = self.xh @ self.design.foup_acc_rows.T + self._cmd @ self.design.foup_acc_d.T
        log = getattr(self, "estimate_log", None)
        if log is not None and self._k < len(log):
            log[self._k] = self.foup_acc_estimate[0]
        self._k += 1
        if self._fresh:
            self.last_mm[...] = x_mm
            self._fresh = False
        self.vel_mm *= self.alpha
        self.vel_mm += (1.0 - self.alpha) * (x_mm - self.last_mm) / self.dt
        self.last_mm[...] = x_mm
        if self.authority is not None:
            kp, kd = self.centring
            centre = -(kp * x_mm + kd * self.vel_mm)
            self._cmd[...] = self.authority(x_mm, self.vel_mm) * (self._cmd - centre) + centre
        cur = self.governor(self._cmd, x_hu, x_mm, self.vel_mm)
        np.clip(cur, -self.limit, self.limit, out=cur)
        self.u_prev[...] = cur
        return cur

