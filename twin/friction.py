"""Friction laws of the actuation-VCA linear bearing and a one-axis scene running them behind the plant interface.

The thesis (Figures 3-3, 3-5; future work 6) blames the linear bearing of the actuation-VCA coil for the lag
of its measured FRF behind the fitted model and leaves the mechanism open. The laws here:

- none: the friction-free twin;
- Coulomb: MuJoCo's ``frictionloss`` constraint on the bearing joint (:class:`FrictionLoss`, what
  ``load_model(friction=True)`` ships, or another level), or :func:`coulomb` applied per step;
- Stribeck: ``F = g(v) sign(v) + sigma2 v`` with ``g(v) = Fc + (Fs - Fc) exp(-(v/vs)^2)``;
- LuGre (Canudas de Wit et al., IEEE TAC 40(3), 1995): bristle deflection ``z``,
  ``dz/dt = v - sigma0 |v| z / g(v)``, ``F = sigma0 z + sigma1 dz/dt + sigma2 v``.

How each law enters the simulation (:class:`BearingPlant`; the scene's ``frictionloss`` set to 0 for both):

- Stribeck: as a velocity-dependent damper on the bearing dof, ``c = g(v) / max(|v|, v_reg)`` written into
  ``dof_damping`` each step, so MuJoCo's implicit integrator applies ``F = c v[k+1]`` (backward Euler in
  velocity): stable for any ``v_reg``, and a stuck bearing holds up to ``g(0) = Fs``. Applied explicitly
  (``qfrc_applied = -g sign(v)``) a sign law chatters by ``Fs dt / m`` = 3e-4 m/s per step on the 0.5 kg coil,
  as large as the sweep's velocities at low frequency. ``sigma2`` joins the joint's damping (exact).
- LuGre: ``qfrc_applied = -(sigma0 z + sigma1 dz/dt)`` with ``z`` advanced by the exact solution of its ODE at
  constant ``v`` over the step, ``z' = z e^-h + v dt (1 - e^-h)/h``, ``h = sigma0 |v| dt / g(v)`` (no step
  limit however stiff the bristles); ``sigma2`` joins the joint's damping.

:func:`force_trace` and :func:`describing_function` give a law's force under a sinusoidal stroke and its
first harmonic, which predicts the lag a law adds (:func:`df_lag_deg`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import mujoco
import numpy as np

from twin import names
from twin.errors import DivergenceError, InputError
from twin.identify import axis_names
from twin.scenes import home_qpos, load_model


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
#: Fs 1.5 N, vs 1e-3 m/s. :mod:`twin.studies.friction_models` keeps these shapes and calibrates the force
#: level (Fc, Fs together).
CANUDAS_LUGRE = LuGre(sigma0_npm=1e5, sigma1_nspm=math.sqrt(1e5), sigma2_nspm=0.4, fc_n=1.0, fs_n=1.5, vs_mps=1e-3)
CANUDAS_STRIBECK = Stribeck(fc_n=1.0, fs_n=1.5, vs_mps=1e-3, sigma2_nspm=0.4)


def bearing_dof(model: mujoco.MjModel, axis: str = "x") -> int:
    """dof index of the actuation-VCA coil's linear bearing on ``axis``."""
    return int(model.jnt_dofadr[model.joint(names.disturbance_vca(axis)).id])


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
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(names.HOME).id)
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


def law_parameters(law) -> dict:
    """The law as JSON (name and SI parameters)."""
    if law is None:
        return {"law": "none"}
    return {"law": type(law).__name__, **asdict(law)}


def law_from_parameters(params: dict):
    """The law of :func:`law_parameters`' JSON (None for ``"none"``)."""
    kind = params["law"]
    fields_ = {k: v for k, v in params.items() if k != "law"}
    return None if kind == "none" else {"Stribeck": Stribeck, "LuGre": LuGre, "FrictionLoss": FrictionLoss}[kind](
        **fields_)


def shipped_friction_n(scene, axis: str = "x") -> float:
    """The scene's bearing ``frictionloss`` [N] (set by ``twin.calibrate.bearing_friction_n``)."""
    model = load_model(scene)
    return float(model.dof_frictionloss[bearing_dof(model, axis)])
