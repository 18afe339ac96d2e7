"""Friction laws of the actuation-VCA linear bearing and the study of which one lags the twin as measured.

The thesis (Figures 3-3, 3-5; future work 6) finds the measured FRF lagging its fitted linear model by about
15 deg (testbed + hand unit, eq 3.8) and 8 deg (single-axis FOUP, eq 3.12), blames the linear bearing of
the actuation-VCA coil and leaves the mechanism open. Four laws are compared on the twin:

- none: the friction-free twin (the lag must vanish: a check of the measurement itself);
- Coulomb: MuJoCo's ``frictionloss`` constraint on the bearing joint (what ``load_model(friction=True)``
  ships, and a recalibrated level);
- Stribeck: ``F = g(v) sign(v) + sigma2 v`` with ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``;
- LuGre (Canudas de Wit et al., IEEE TAC 40(3), 1995): bristle deflection ``z``,
  ``dz/dt = v - sigma0 |v| z / g(v)``, ``F = sigma0 z + sigma1 dz/dt + sigma2 v``.

How each law enters the simulation (the scene's ``frictionloss`` set to 0 for both):

- Stribeck: as a velocity-dependent damper on the bearing dof, ``c = g(v) / max(|v|, v_reg)`` written into
  ``dof_damping`` each step, so MuJoCo's implicit integrator applies ``F = c v[k+1]`` (backward Euler in
  velocity): stable for any ``v_reg``, and a stuck bearing holds up to ``g(0) = Fs``. Applied explicitly
  (``qfrc_applied = -g sign(v)``) a sign law chatters by ``Fs dt / m`` = 3e-4 m/s per step on the 0.5 kg coil,
  as large as the sweep's velocities at low frequency. ``sigma2`` joins the joint's damping (exact).
- LuGre: ``qfrc_applied = -(sigma0 z + sigma1 dz/dt)`` with ``z`` advanced by the exact solution of its ODE at
  constant ``v`` over the step, ``z' = z e^-h + v dt (1 - e^-h)/h``, ``h = sigma0 |v| dt / g(v)`` (no step
  limit however stiff the bristles); ``sigma2`` joins the joint's damping.

The lag is measured as on the testbed (``sysid.sweep`` lock-in, current adapted to 200 um of hand-unit
motion) at a handful of frequencies, against the friction-free linear model (the twin's
``mjd_transitionFD`` linearization). A describing function (``describing_function``) predicts it and sets
the calibration's first guess.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import mujoco
import numpy as np

from sysid.plant import InputError
from sysid.lockin import lockin
from sysid.sweep import check_grid
from twin.identify import axis_names, has_foup
from twin.linearize import linearize
from twin.scenes import home_qpos, load_model, scene_name

#: the thesis' extra lag of the measurement behind its fitted model [deg] (Figures 3-3, 3-5)
THESIS_LAG_DEG = {"hand_unit_x": 15.0, "foup_x": 8.0}
#: hand-unit amplitude of the thesis' sweeps (section 3.2.1) [m]
SWEEP_AMPLITUDE_M = 200e-6


def _check(owner: str, **values: float) -> None:
    for name, (v, strict) in values.items():
        if not np.isfinite(v) or v < 0 or (strict and v == 0):
            raise InputError(f"{owner} {name} = {v} must be {'> 0' if strict else '>= 0'}")


class _StribeckCurve:
    """The Stribeck curve shared by the laws: ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)`` [N] plus ``sigma2 v``."""

    fc_n: float
    fs_n: float
    vs_mps: float
    sigma2_nspm: float

    def _check_breakaway(self) -> None:
        if self.fs_n < self.fc_n:
            raise InputError(f"{type(self).__name__} breakaway fs_n = {self.fs_n} N must be >= Coulomb "
                             f"fc_n = {self.fc_n} N")

    def curve(self, v_mps):
        """Stribeck curve ``g(v)`` [N]: the sliding friction magnitude at velocity ``v``."""
        return self.fc_n + (self.fs_n - self.fc_n) * np.exp(-(np.asarray(v_mps) / self.vs_mps) ** 2)

    def steady_force(self, v_mps):
        """Force at constant velocity [N], positive along ``v`` (it acts on the bearing as ``-force``):
        ``g(v) sign(v) + sigma2 v``."""
        v = np.asarray(v_mps, dtype=float)
        return self.curve(v) * np.sign(v) + self.sigma2_nspm * v

    def scaled(self, level: float):
        """The same law with its force levels (``fc_n``, ``fs_n``) times ``level``."""
        return replace(self, fc_n=self.fc_n * level, fs_n=self.fs_n * level)


@dataclass(frozen=True)
class Stribeck(_StribeckCurve):
    """Static friction map: Coulomb ``fc_n`` [N], breakaway ``fs_n`` [N] >= Coulomb, Stribeck velocity
    ``vs_mps`` [m/s], viscous ``sigma2_nspm`` [N s/m]; ``v_reg_mps`` [m/s] the regularization velocity of the
    simulation (below it the bearing is stuck). ``fs_n == fc_n`` is Coulomb friction."""

    fc_n: float
    fs_n: float
    vs_mps: float = 1e-3
    sigma2_nspm: float = 0.0
    v_reg_mps: float = 1e-6

    def __post_init__(self):
        _check("Stribeck", fc_n=(self.fc_n, False), fs_n=(self.fs_n, False), vs_mps=(self.vs_mps, True),
               sigma2_nspm=(self.sigma2_nspm, False), v_reg_mps=(self.v_reg_mps, True))
        self._check_breakaway()

    def force(self, v_mps):
        """Friction force at velocity ``v`` [N], positive along ``v``: the static map."""
        return self.steady_force(v_mps)


def coulomb(fc_n: float) -> Stribeck:
    """Coulomb friction ``fc_n`` [N] as the Stribeck law with no breakaway excess and no viscous part."""
    return Stribeck(fc_n, fc_n)


@dataclass(frozen=True)
class LuGre(_StribeckCurve):
    """LuGre bristle model: stiffness ``sigma0_npm`` [N/m], bristle damping ``sigma1_nspm`` [N s/m], viscous
    ``sigma2_nspm`` [N s/m] and the Stribeck curve (``fc_n``, ``fs_n`` [N], ``vs_mps`` [m/s]);
    :meth:`steady_force` is its force at constant velocity."""

    sigma0_npm: float
    sigma1_nspm: float
    sigma2_nspm: float
    fc_n: float
    fs_n: float
    vs_mps: float

    def __post_init__(self):
        _check("LuGre", sigma0_npm=(self.sigma0_npm, True), sigma1_nspm=(self.sigma1_nspm, False),
               sigma2_nspm=(self.sigma2_nspm, False), fc_n=(self.fc_n, True), fs_n=(self.fs_n, True),
               vs_mps=(self.vs_mps, True))
        self._check_breakaway()

    def update(self, z_m: float, v_mps: float, dt_s: float) -> float:
        """Bristle deflection after ``dt_s`` at constant velocity ``v`` [m]: the exact solution of
        ``dz/dt = v - a z``, ``a = sigma0 |v| / g(v)``."""
        g = self.fc_n + (self.fs_n - self.fc_n) * math.exp(-(v_mps / self.vs_mps) ** 2)
        h = self.sigma0_npm * abs(v_mps) * dt_s / g
        e = math.exp(-h)
        return z_m * e + v_mps * dt_s * (-math.expm1(-h) / h if h > 1e-12 else 1.0 - 0.5 * h)

    def force(self, z_m: float, z_next_m: float, v_mps: float, dt_s: float) -> float:
        """Friction force over a step from ``z_m`` to ``z_next_m`` at velocity ``v`` [N], positive along ``v``."""
        return self.sigma0_npm * z_next_m + self.sigma1_nspm * (z_next_m - z_m) / dt_s + self.sigma2_nspm * v_mps


@dataclass(frozen=True)
class FrictionLoss:
    """MuJoCo's Coulomb ``frictionloss`` constraint on the bearing: ``fc_n`` [N], None for the scene's value.

    ``impedance`` (0, 1), if given, replaces the constraint's ``solimp`` d0 = d_width (MuJoCo default 0.9,
    0.95). The constraint is soft: below a velocity set by ``(1 - d) / d`` it acts as a damper, not as
    Coulomb friction (measured: 2.4 deg of lag at 0.5 Hz on ``hand_unit_x`` where a hard Coulomb law of the
    same force gives 12.4 deg; ``impedance=0.9999`` gives 12.4 deg).
    """

    fc_n: float | None = None
    impedance: float | None = None

    def __post_init__(self):
        if self.fc_n is not None:
            _check("frictionloss", fc_n=(self.fc_n, False))
        if self.impedance is not None and not (0 < self.impedance < 1):
            raise InputError(f"frictionloss impedance = {self.impedance} must be in (0, 1)")

    def scaled(self, level: float) -> "FrictionLoss":
        if self.fc_n is None:
            raise InputError("scale a FrictionLoss with an explicit fc_n")
        return replace(self, fc_n=self.fc_n * level)


#: Canudas de Wit et al. (1995), Table: sigma0 1e5 N/m, sigma1 sqrt(1e5) N s/m, sigma2 0.4 N s/m, Fc 1 N,
#: Fs 1.5 N, vs 1e-3 m/s. The study keeps these shapes and calibrates the force level (Fc, Fs together).
CANUDAS_LUGRE = LuGre(sigma0_npm=1e5, sigma1_nspm=math.sqrt(1e5), sigma2_nspm=0.4, fc_n=1.0, fs_n=1.5, vs_mps=1e-3)
CANUDAS_STRIBECK = Stribeck(fc_n=1.0, fs_n=1.5, vs_mps=1e-3, sigma2_nspm=0.4)


def bearing_dof(model: mujoco.MjModel, axis: str = "x") -> int:
    """dof index of the actuation-VCA coil's linear bearing on ``axis``."""
    return int(model.jnt_dofadr[model.joint(f"disturbance_vca_{axis}").id])


class BearingPlant:
    """A one-axis scene with a chosen bearing friction law, behind the :class:`sysid.plant.Plant` interface.

    One copy, stepped from Python (the laws need a per-step update); names resolved once, nothing allocated
    per step. Readings are ideal (no quantization): the lag measured is the friction's alone.

    Parameters
    ----------
    scene : str or Path
    law : None, FrictionLoss, Stribeck or LuGre
        None: friction off.
    axis : {"x", "y"}
    """

    max_parallel = 1

    def __init__(self, scene, law=None, axis: str = "x"):
        if law is not None and not isinstance(law, (FrictionLoss, Stribeck, LuGre)):
            raise InputError(f"friction law {law!r} must be None, FrictionLoss, Stribeck or LuGre")
        model = load_model(scene, friction=isinstance(law, FrictionLoss))
        act, sen = axis_names(model, axis)
        self.dof = bearing_dof(model, axis)
        if isinstance(law, FrictionLoss) and law.fc_n is not None:
            model.dof_frictionloss[self.dof] = law.fc_n
        if isinstance(law, FrictionLoss) and law.impedance is not None:
            model.dof_solimp[self.dof, :2] = law.impedance
        if isinstance(law, (Stribeck, LuGre)):
            model.dof_frictionloss[self.dof] = 0.0
            model.dof_damping[self.dof] += law.sigma2_nspm
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_SENSOR)  # the output is qpos
        self.model, self.law, self.dt = model, law, float(model.opt.timestep)
        self.inputs, self.outputs = (act,), (sen,)
        self._act = int(model.actuator(act).id)
        self._qadr = int(model.jnt_qposadr[model.sensor_objid[model.sensor(sen).id]])
        self.input_limits = model.actuator_ctrlrange[[self._act]].copy()
        self._damping0 = float(model.dof_damping[self.dof])
        home_qpos(model)  # refuses a scene without its rest state before any run
        self.reset(1)

    def reset(self, n: int = 1) -> None:
        if n != 1:
            raise ValueError(f"BearingPlant runs one copy, asked for {n}")
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        mujoco.mj_forward(self.model, self.data)
        self.model.dof_damping[self.dof] = self._damping0
        self.z_m = 0.0
        self._warnings = int(self.data.warning.number.sum())

    def advance(self, current_a: np.ndarray, copies=None) -> np.ndarray:
        u = np.asarray(current_a, dtype=float)
        if u.ndim != 3 or u.shape[0] != 1 or u.shape[2] != 1:
            raise InputError(f"current must be (copies=1, steps, inputs=1), got {u.shape}")
        col = u[0, :, 0]
        y = np.empty((1, len(col), 1))
        row = y[0, :, 0]
        if isinstance(self.law, Stribeck):
            self._run_stribeck(col, row)
        elif isinstance(self.law, LuGre):
            self._run_lugre(col, row)
        else:
            self._run_plain(col, row)
        if not np.all(np.isfinite(row)) or int(self.data.warning.number.sum()) != self._warnings:
            from twin.plant import DivergenceError

            raise DivergenceError(f"bearing friction run diverged by t = {self.data.time:.4f} s ({self.law})")
        return y

    def _run_plain(self, col, row):
        m, d, step, a, q = self.model, self.data, mujoco.mj_step, self._act, self._qadr
        ctrl, qpos = d.ctrl, d.qpos
        for k in range(len(col)):
            ctrl[a] = col[k]
            row[k] = qpos[q]
            step(m, d)

    def _run_stribeck(self, col, row):
        m, d, step, a, q, j = self.model, self.data, mujoco.mj_step, self._act, self._qadr, self.dof
        ctrl, qpos, qvel, damping, exp = d.ctrl, d.qpos, d.qvel, m.dof_damping, math.exp
        law = self.law
        fc, dfs, inv_vs, v_reg, b0 = law.fc_n, law.fs_n - law.fc_n, 1.0 / law.vs_mps, law.v_reg_mps, self._damping0
        for k in range(len(col)):
            v = qvel[j]
            av = v if v >= 0.0 else -v
            s = av * inv_vs
            damping[j] = b0 + (fc + dfs * exp(-s * s)) / (av if av > v_reg else v_reg)
            ctrl[a] = col[k]
            row[k] = qpos[q]
            step(m, d)

    def _run_lugre(self, col, row):
        m, d, step, a, q, j = self.model, self.data, mujoco.mj_step, self._act, self._qadr, self.dof
        ctrl, qpos, qvel, qfrc, exp, expm1 = d.ctrl, d.qpos, d.qvel, d.qfrc_applied, math.exp, math.expm1
        law, dt = self.law, self.dt
        fc, dfs, inv_vs, s0, s1 = law.fc_n, law.fs_n - law.fc_n, 1.0 / law.vs_mps, law.sigma0_npm, law.sigma1_nspm
        z = self.z_m
        for k in range(len(col)):
            v = qvel[j]
            av = v if v >= 0.0 else -v
            s = av * inv_vs
            h = s0 * av * dt / (fc + dfs * exp(-s * s))
            z_next = z * exp(-h) + v * dt * (-expm1(-h) / h if h > 1e-12 else 1.0 - 0.5 * h)
            qfrc[j] = -(s0 * z_next + s1 * (z_next - z) / dt)
            z = z_next
            ctrl[a] = col[k]
            row[k] = qpos[q]
            step(m, d)
        self.z_m = z


def force_trace(law, amplitude_m: float, f_hz: float, *, samples: int = 2000, periods: int = 3):
    """Friction force over one period of ``x = X sin(theta)`` [N], positive along the velocity.

    Returns ``(theta [rad], v [m/s], force [N])`` at ``samples`` mid-sample phases; LuGre is integrated over
    ``periods`` periods from ``z = 0`` and the last one returned. ``FrictionLoss`` is treated as Coulomb.
    """
    theta = 2 * np.pi * (np.arange(samples) + 0.5) / samples
    v = amplitude_m * 2 * np.pi * f_hz * np.cos(theta)
    if isinstance(law, FrictionLoss):
        if law.fc_n is None:
            raise InputError("the force of a FrictionLoss needs its fc_n")
        law = coulomb(law.fc_n)
    if law is None:
        return theta, v, np.zeros_like(v)
    if isinstance(law, Stribeck):
        return theta, v, law.force(v)
    dt = 1.0 / (f_hz * samples)
    force = np.empty(samples)
    z = 0.0
    for _ in range(periods):
        for k in range(samples):
            z_next = law.update(z, float(v[k]), dt)
            force[k] = law.force(z, z_next, float(v[k]), dt)
            z = z_next
    return theta, v, force


def describing_function(law, amplitude_m: float, f_hz, **kw) -> np.ndarray:
    """Complex describing function ``N`` [N/m] of a friction law under ``x = X sin(2 pi f t)``.

    The first harmonic of the friction force, ``F1 = N X``, as the lock-in reads it (real part in phase with
    ``x``, imaginary part with the velocity). Coulomb: ``N = j 4 Fc / (pi X)``. ``kw`` go to
    :func:`force_trace`.
    """
    f = np.atleast_1d(np.asarray(f_hz, dtype=float))
    out = np.empty(len(f), dtype=complex)
    for i, fi in enumerate(f):
        theta, _, force = force_trace(law, amplitude_m, float(fi), **kw)
        out[i] = complex(2 * np.mean(force * np.sin(theta)), 2 * np.mean(force * np.cos(theta))) / amplitude_m
    return out


def df_lag_deg(n_npm: np.ndarray, h_m_per_n: np.ndarray) -> np.ndarray:
    """Lag [deg] of ``x/F = H / (1 + N H)`` behind ``H`` (friction at the driven, measured dof)."""
    return np.degrees(np.angle(1.0 + np.asarray(n_npm) * np.asarray(h_m_per_n)))


def band(scene, points: int = 6, fmin_hz: float = 0.5) -> np.ndarray:
    """``points`` log-spaced frequencies from ``fmin_hz`` to the top of the thesis' grid (25 Hz without the
    FOUP, 15 Hz with it) [Hz]."""
    top = 15.0 if has_foup(load_model(scene)) else 25.0
    if points < 2 or not (0 < fmin_hz < top):
        raise InputError(f"band: points = {points} must be >= 2 and fmin = {fmin_hz} Hz in (0, {top})")
    return np.geomspace(fmin_hz, top, points)


@dataclass
class Linear:
    """The friction-free linear model of a scene: drive-point response ``H`` [m/N] and force constant [N/A]."""

    scene: str
    h_m_per_n: np.ndarray
    gear_n_per_a: float
    f_hz: np.ndarray


def linear_model(scene, f_hz, axis: str = "x") -> Linear:
    model = load_model(scene)
    act, sen = axis_names(model, axis)
    gear = float(model.actuator(act).gear[0])
    h = linearize(model, home_qpos(model)).frequency_response(act, sen, f_hz) / gear
    return Linear(scene_name(scene), h, gear, np.asarray(f_hz, dtype=float))


def _dwell(plant: BearingPlant, current_a: float, f_hz: float, theta: float, periods: int, settle_tol: float,
           max_settle_s: float) -> tuple[complex, float, float]:
    """Sine dwell at a fixed current: settle (one-period lock-ins agreeing to ``settle_tol``, at least two
    periods, at most ``max_settle_s``), then lock in ``periods`` periods. Returns (phasor of the output,
    phase at the end [rad], simulated time [s])."""
    w = 2 * np.pi * f_hz * plant.dt
    n_period = max(1, int(round(1.0 / (f_hz * plant.dt))))

    def run(n):
        nonlocal theta
        th = theta + w * np.arange(n)
        theta = float((theta + w * n) % (2 * np.pi))
        return lockin(plant.advance((current_a * np.sin(th))[None, :, None])[0, :, 0], th)

    last, settled = None, 0
    while True:
        y = run(n_period)
        settled += n_period
        if (settled >= 2 * n_period and abs(y - last) <= settle_tol * abs(y)) or settled * plant.dt >= max_settle_s:
            break
        last = y
    return run(periods * n_period), theta, (settled + periods * n_period) * plant.dt


def measure_lag(scene, law, f_hz, *, lin: Linear | None = None, amplitude_m: float = SWEEP_AMPLITUDE_M,
                periods: int = 4, settle_tol: float = 3e-3, max_settle_s: float = 3.0, amplitude_tol: float = 0.02,
                max_dwells: int = 8, on_frequency=None) -> dict:
    """Lock-in sweep of the twin with ``law`` at each frequency, lag behind the friction-free linear model.

    As section 3.2.1 (``sysid.lockin``, the current adapted to the output amplitude, eqs 3.5-3.7), but the
    adaptation is repeated at each frequency until the bearing moves by ``amplitude_m`` within
    ``amplitude_tol``: friction makes the gain depend on the amplitude, and the one-step rule
    ``I = X / |H|`` then overshoots back and forth near a resonance (601, 122, 273, 169, 220, 189, 206 um on
    ``hand_unit_x`` at 11.4 Hz) or runs away where the bristles hold. Each frequency starts from rest at
    the linear model's current; the next current is a log-log secant on the measured amplitudes; the sine
    runs on continuously, each dwell settling before its window.

    Returns
    -------
    dict
        ``f_hz``, ``lag_deg`` (positive: the twin lags), ``median_lag_deg``, ``output_amplitude_m``,
        ``amplitude_converged`` (per frequency), ``simulated_s``.
    """
    f = np.asarray(f_hz, dtype=float)
    lin = lin if lin is not None else linear_model(scene, f)
    plant = BearingPlant(scene, law)
    check_grid(f, plant.dt)
    i_max = float(np.min(np.abs(plant.input_limits)))
    lags, amps, converged, sim = [], [], [], 0.0
    for fi, hi in zip(f, lin.h_m_per_n):
        plant.reset(1)
        current, theta, tried = min(amplitude_m / (abs(hi) * lin.gear_n_per_a), i_max), 0.0, []
        for _ in range(max_dwells):
            y, theta, t = _dwell(plant, current, float(fi), theta, periods, settle_tol, max_settle_s)
            sim += t
            tried.append((current, abs(y)))
            if abs(abs(y) / amplitude_m - 1) <= amplitude_tol:
                break
            slope = 1.0  # d ln(amplitude) / d ln(current): 1 for a linear plant
            if len(tried) > 1 and tried[-1][0] != tried[-2][0] and tried[-1][1] > 0 and tried[-2][1] > 0:
                slope = float(np.clip(np.log(tried[-1][1] / tried[-2][1]) / np.log(tried[-1][0] / tried[-2][0]),
                                      0.3, 5.0))
            current = float(min(current * (amplitude_m / max(abs(y), 1e-12)) ** (1.0 / slope), i_max))
        h_meas = y / current / lin.gear_n_per_a
        lags.append(float(np.degrees(np.angle(hi / h_meas))))
        amps.append(float(abs(y)))
        converged.append(bool(abs(abs(y) / amplitude_m - 1) <= amplitude_tol))
        if on_frequency is not None:
            on_frequency()
    return {"f_hz": f.tolist(), "lag_deg": lags, "median_lag_deg": float(np.median(lags)),
            "output_amplitude_m": amps, "amplitude_converged": converged, "simulated_s": sim}


def df_median_lag(law, lin: Linear, amplitude_m: float = SWEEP_AMPLITUDE_M) -> float:
    return float(np.median(df_lag_deg(describing_function(law, amplitude_m, lin.f_hz), lin.h_m_per_n)))


def df_level(shape, lin: Linear, target_deg: float, amplitude_m: float = SWEEP_AMPLITUDE_M) -> float:
    """Force-level factor of ``shape`` whose describing function puts the median lag at ``target_deg``."""
    from scipy.optimize import brentq

    def err(log_level):
        return df_median_lag(shape.scaled(math.exp(log_level)), lin, amplitude_m) - target_deg

    # the median is not monotonic in the level (LuGre: stiff enough, the bristles hold and the lag falls
    # again): the first crossing on a log grid is the weakest friction that lags by the target
    grid = np.log(np.geomspace(1e-3, 1e2, 21))
    errs = [err(g) for g in grid]
    for a, b, ea, eb in zip(grid[:-1], grid[1:], errs[:-1], errs[1:]):
        if ea <= 0 <= eb:
            return float(math.exp(brentq(err, a, b, xtol=1e-4)))
    raise InputError(f"no force level of {shape} lags the median by {target_deg} deg (describing function, "
                     f"levels 1e-3..1e2: {min(errs) + target_deg:.1f}..{max(errs) + target_deg:.1f} deg)")


def law_parameters(law) -> dict:
    """The law as JSON (name and SI parameters)."""
    if law is None:
        return {"law": "none"}
    return {"law": type(law).__name__, **asdict(law)}


def calibrate(scene, shape, target_deg: float, f_hz, *, lin: Linear, tol_deg: float = 0.5, max_runs: int = 3,
              on_frequency=None, **kw) -> dict:
    """Force level of ``shape`` (``shape.scaled(level)``) whose measured median lag is ``target_deg``.

    First guess from the describing function (:func:`df_level`); then sweeps, the level corrected by
    ``tan(target) / tan(measured)`` after the first and by a secant after that, until the median is within
    ``tol_deg`` or ``max_runs`` sweeps are done. Returns the closest run: ``level``, ``law``, ``measured``
    (:func:`measure_lag`) and the ``history`` of (level, median lag).
    """
    level = df_level(shape, lin, target_deg)
    runs = []
    for i in range(max_runs):
        r = measure_lag(scene, shape.scaled(level), f_hz, lin=lin, on_frequency=on_frequency, **kw)
        runs.append((level, r))
        err = r["median_lag_deg"] - target_deg
        if abs(err) <= tol_deg or i == max_runs - 1:
            break
        if len(runs) == 1 or runs[-1][1]["median_lag_deg"] == runs[-2][1]["median_lag_deg"]:
            measured = max(r["median_lag_deg"], 0.1)
            level *= math.tan(math.radians(target_deg)) / math.tan(math.radians(measured))
        else:
            (l0, r0), (l1, r1) = runs[-2], runs[-1]
            slope = (r1["median_lag_deg"] - r0["median_lag_deg"]) / (l1 - l0)
            level = max(l1 - err / slope, 0.1 * l1) if slope > 0 else l1 * 1.2 if err < 0 else l1 / 1.2
    level, best = min(runs, key=lambda lr: abs(lr[1]["median_lag_deg"] - target_deg))
    return {"level": level, "law": shape.scaled(level), "measured": best,
            "history": [{"level": lv, "median_lag_deg": rr["median_lag_deg"]} for lv, rr in runs]}


#: the study's laws: name -> shape whose force level is calibrated (None: not calibrated)
SHAPES = {"coulomb": coulomb(1.0), "stribeck": CANUDAS_STRIBECK, "lugre": CANUDAS_LUGRE}


def shipped_friction_n(scene, axis: str = "x") -> float:
    """The scene's bearing ``frictionloss`` [N] (set by ``twin.calibrate.bearing_friction_n``)."""
    model = load_model(scene)
    return float(model.dof_frictionloss[bearing_dof(model, axis)])


def _summary(lin: Linear, law, measured: dict) -> dict:
    f = np.asarray(measured["f_hz"])
    lag = np.asarray(measured["lag_deg"])
    df = df_lag_deg(describing_function(law, SWEEP_AMPLITUDE_M, f), lin.h_m_per_n)
    below = f < top_resonance_hz(lin.scene)
    return {"parameters": law_parameters(law), **measured,
            "range_below_top_resonance_deg": [float(lag[below].min()), float(lag[below].max())],
            "df_lag_deg": df.tolist(), "df_median_lag_deg": float(np.median(df))}


def top_resonance_hz(scene) -> float:
    """Highest resonance of the friction-free linear model within the thesis' grid [Hz]."""
    from sysid.features import extrema

    top = 15.0 if has_foup(load_model(scene)) else 25.0
    fine = np.arange(0.2, top, 0.005)
    lin = linear_model(scene, fine)
    return float(max(extrema(fine, lin.h_m_per_n)["resonances_hz"]))


def _case(task: tuple) -> tuple:
    """One study case (run in a worker): ``(kind, scene, law_name, points, fmin_hz, periods, tol_deg, level)``."""
    kind, s, law_name, points, fmin_hz, periods, tol_deg, level = task[:8]
    tick = task[8] if len(task) > 8 else None
    f = band(s, points, fmin_hz)
    lin = linear_model(s, f)

    def on_frequency():
        if tick is not None:
            tick.put(1)

    if kind == "fixed":
        law = None if law_name == "none" else FrictionLoss(shipped_friction_n(s))
        out = _summary(lin, law, measure_lag(s, law, f, lin=lin, periods=periods, on_frequency=on_frequency))
    elif kind == "calibrate":
        cal = calibrate(s, SHAPES[law_name], THESIS_LAG_DEG[scene_name(s)], f, lin=lin, tol_deg=tol_deg,
                        periods=periods, on_frequency=on_frequency)
        out = {**_summary(lin, cal["law"], cal["measured"]), "level": cal["level"], "calibration": cal["history"]}
    else:  # "level": a given force level
        law = SHAPES[law_name].scaled(level)
        out = {**_summary(lin, law, measure_lag(s, law, f, lin=lin, periods=periods, on_frequency=on_frequency)),
               "level": level}
    return kind, scene_name(s), law_name, out


def _run_cases(tasks: list[tuple], workers: int, bar, done) -> None:
    """Run ``tasks`` through :func:`_case` on ``workers`` processes (1: here), ``done(result)`` for each."""
    if workers <= 1:
        for t in tasks:
            done(_case(t + (None,)))
        return
    import multiprocessing as mp
    import queue
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager, ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        ticks = manager.Queue()
        pending = {pool.submit(_case, t + (ticks,)) for t in tasks}
        try:
            while pending:
                finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                while True:
                    try:
                        bar.update(ticks.get_nowait())
                    except queue.Empty:
                        break
                bar.total = max(bar.total, bar.n)
                for fut in finished:
                    done(fut.result())
        except BaseException:
            for fut in pending:
                fut.cancel()
            raise


def study(scenes=("hand_unit_x", "foup_x"), *, points: int = 6, fmin_hz: float = 0.5, periods: int = 4,
          tol_deg: float = 0.5, workers: int | None = None, progress: bool = True, on_case=None) -> dict:
    """Lag of every law on every scene; each law's force level calibrated per scene to the thesis' lag.

    Laws: ``none``; ``coulomb_mujoco`` (the scene's shipped ``frictionloss`` as MuJoCo applies it);
    ``coulomb``, ``stribeck`` and ``lugre`` (:data:`SHAPES`, force level calibrated by :func:`calibrate`).
    Then the one-bearing check: each law at the first scene's calibrated level, run on the other scenes.
    Cases run on ``workers`` processes (default: 2 or the cores there are); each case is deterministic, so
    the result does not depend on it.

    Returns the results as a JSON-ready dict; ``on_case(results)`` is called after each case.
    """
    import os

    from tqdm import tqdm

    names = [scene_name(s) for s in scenes]
    for n in names:
        if n not in THESIS_LAG_DEG:
            raise InputError(f"scene {n!r} has no thesis lag to calibrate to; use {', '.join(THESIS_LAG_DEG)}")
    workers = workers or min(2, os.cpu_count() or 1)
    res = {"amplitude_m": SWEEP_AMPLITUDE_M, "periods": periods, "tol_deg": tol_deg,
           "scenes": {n: {"thesis_lag_deg": THESIS_LAG_DEG[n], "f_hz": band(s, points, fmin_hz).tolist(),
                          "top_resonance_hz": top_resonance_hz(s)} for s, n in zip(scenes, names)},
           "laws": {}, "one_bearing": {}}
    tasks = [("fixed", s, law, points, fmin_hz, periods, tol_deg, None) for s in scenes
             for law in ("none", "coulomb_mujoco")]
    tasks += [("calibrate", s, law, points, fmin_hz, periods, tol_deg, None) for s in scenes for law in SHAPES]
    # a calibration takes 1-3 sweeps: counted as 2 until it is done
    bar = tqdm(total=points * (len(tasks) + len(SHAPES) * (len(scenes) + len(scenes) - 1)), unit="freq",
               desc="friction study", disable=not progress)

    def done(result):
        kind, name, law_name, out = result
        res["one_bearing" if kind == "level" else "laws"].setdefault(law_name, {})[name] = out
        if progress and workers <= 1:
            bar.update(points)
        bar.set_postfix_str(f"{name} {law_name} done")
        if on_case:
            on_case(res)

    try:
        _run_cases(tasks, workers, bar, done)
        first = names[0]
        _run_cases([("level", s, law, points, fmin_hz, periods, tol_deg, res["laws"][law][first]["level"])
                    for s in scenes[1:] for law in SHAPES], workers, bar, done)
    finally:
        bar.total = bar.n
        bar.close()
    order = ["none", "coulomb_mujoco", *SHAPES]  # the same key order whichever case finished first
    res["laws"] = {k: {n: res["laws"][k][n] for n in names} for k in order}
    res["one_bearing"] = {k: {n: {**res["one_bearing"][k][n], "level_from": first} for n in names[1:]}
                          for k in SHAPES}
    res["reproduces_both"] = [k for k, v in res["laws"].items()
                              if all(abs(v[n]["median_lag_deg"] - THESIS_LAG_DEG[n]) <= tol_deg for n in names)]
    res["one_bearing_reproduces_both"] = [
        k for k, v in res["one_bearing"].items()
        if all(abs(res["laws"][k][first]["median_lag_deg"] - THESIS_LAG_DEG[first]) <= tol_deg
               and abs(v[n]["median_lag_deg"] - THESIS_LAG_DEG[n]) <= tol_deg for n in names[1:])]
    return res


LAW_STYLE = {"none": ("k", "none"), "coulomb_mujoco": ("tab:gray", "Coulomb, MuJoCo frictionloss (shipped)"),
             "coulomb": ("tab:blue", "Coulomb"), "stribeck": ("tab:orange", "Stribeck"),
             "lugre": ("tab:green", "LuGre")}


def _law_from(params: dict):
    kind = params["law"]
    fields_ = {k: v for k, v in params.items() if k != "law"}
    return None if kind == "none" else {"Stribeck": Stribeck, "LuGre": LuGre, "FrictionLoss": FrictionLoss}[kind](
        **fields_)


def figure(res: dict):
    """Lag behind the linear model vs frequency per law and scene, and each calibrated law's force loop."""
    plt = pyplot()

    scenes = list(res["scenes"])
    fig, axes = plt.subplots(1, len(scenes) + 1, figsize=(5.2 * (len(scenes) + 1), 4.4))
    for ax, s in zip(axes, scenes):
        for law, per_scene in res["laws"].items():
            if s not in per_scene:
                continue
            color, label = LAW_STYLE[law]
            r = per_scene[s]
            ax.semilogx(r["f_hz"], r["lag_deg"], "o-", color=color, ms=4, label=f"{label} ({r['median_lag_deg']:.1f})")
            ax.semilogx(r["f_hz"], r["df_lag_deg"], ":", color=color, lw=0.9)
        for law, per_scene in res.get("one_bearing", {}).items():
            if s in per_scene:
                r = per_scene[s]
                ax.semilogx(r["f_hz"], r["lag_deg"], "x--", color=LAW_STYLE[law][0], ms=5, lw=0.8,
                            label=f"{LAW_STYLE[law][1]}, {r['level_from']} level ({r['median_lag_deg']:.1f})")
        target = res["scenes"][s]["thesis_lag_deg"]
        ax.axhline(target, color="r", ls="--", lw=1.0, label=f"thesis {target:g} deg")
        ax.axvline(res["scenes"][s]["top_resonance_hz"], color="0.6", lw=0.6)
        ax.axhline(0, color="0.3", lw=0.5)
        ax.set_title(f"{s}: lag of the twin behind its friction-free linear model\n(median in legend; dotted: "
                     f"describing function)", fontsize=8.5)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("lag [deg]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5, loc="lower left")
    ax = axes[-1]
    first = scenes[0]
    vv = np.linspace(-0.01, 0.01, 801)
    for law in SHAPES:
        if first not in res["laws"].get(law, {}):
            continue
        obj = _law_from(res["laws"][law][first]["parameters"])
        color = LAW_STYLE[law][0]
        _, v, force = force_trace(obj, SWEEP_AMPLITUDE_M, 5.0)
        ax.plot(v * 1e3, force, "-", color=color, lw=1.2, label=f"{LAW_STYLE[law][1]}: 200 um at 5 Hz")
        _, v, force = force_trace(obj, SWEEP_AMPLITUDE_M, 0.5)
        ax.plot(v * 1e3, force, "--", color=color, lw=0.9, label="  and at 0.5 Hz")
        steady = obj.steady_force(vv)
        ax.plot(vv * 1e3, steady, ":", color=color, lw=1.0)
    ax.set_xlabel("bearing velocity [mm/s]")
    ax.set_ylabel("friction force [N]")
    ax.set_title(f"force-velocity, levels calibrated on {first} (dotted: steady state)", fontsize=8.5)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def table(res: dict) -> str:
    """Plain-text table: median lag per law and scene, the level and the sub-resonant range."""
    scenes = list(res["scenes"])
    lines = [f"{'law':<16}" + "".join(f"{s + ' median [deg]':>26}{'range <f_top':>16}" for s in scenes)
             + "  parameters (first scene)"]
    lines.append(f"{'thesis':<16}" + "".join(f"{res['scenes'][s]['thesis_lag_deg']:>26.1f}{'':>16}" for s in scenes))
    for law, per in list(res["laws"].items()) + [(f"{k} (1 bearing)", v) for k, v in res.get("one_bearing", {}).items()]:
        row = f"{law:<16}"
        for s in scenes:
            if s in per:
                lo, hi = per[s]["range_below_top_resonance_deg"]
                row += f"{per[s]['median_lag_deg']:>26.1f}{f'{lo:.1f}..{hi:.1f}':>16}"
            else:
                row += f"{'-':>26}{'':>16}"
        p = next(iter(per.values()))["parameters"]
        row += "  " + ", ".join(f"{k}={v:.4g}" for k, v in p.items() if k != "law" and v is not None)
        lines.append(row)
    return "\n".join(lines)
