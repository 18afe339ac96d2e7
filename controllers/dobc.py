"""Double PI and disturbance-observer-based control (thesis sections 4.2.1-4.2.2, Figure 4-2).

One controller interface, driven one sample at a time by the twin, a linear model or a batch of
simulations (leading batch axis):

    ctl.reset(batch)                       # zero state for ``batch`` independent runs
    current = ctl.step(x_hu, x_mm)         # (batch, n_axes) [m] -> (batch, n_axes) coil current [A]

Signs are physical, not the thesis' (whose VCA orientation is not stated): an inertial actuator pushes
its magnet with ``+gear * i`` and the hand unit with the reaction ``hu_force_per_amp * i`` (``-gear`` for a
magnet on a slide joint of the hand unit, as in the twin). Each loop is negative feedback on its own
error, and the thesis' gains (error in um -> current in A) are converted to SI once, in
:data:`THESIS_GAINS`.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import control
import numpy as np

from controllers.constants import (
    CONTROL_FORCE_CONSTANT_N_PER_A,
    CONTROL_MOVING_MASS_KG,
    CONTROL_PEAK_FORCE_N,
    CONTROL_STROKE_M,
    THESIS_PI_GAINS_UM,
)
from controllers.discrete import SOSBank
from controllers.stroke import AuthorityGain, AuthoritySettings, GovernorSettings, StrokeGovernor

_UM = 1e-6


def _require_gains(gains: dict[str, float], prefix: str, units: str) -> None:
    """A ``ValueError`` naming the first gain that is not finite and >= 0 (``prefix`` before its name, ``units``
    after its value)."""
    for name, v in gains.items():
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{prefix}{name} = {v!r}{units} must be finite and >= 0")


@dataclass(frozen=True)
class PIGains:
    """SI gains: hand-unit loop [A/m, A/(m s)], moving-mass loop [A/m, A/(m s), A s/m].

    ``kd_mm`` damps the magnet's centring loop (the D of the thesis' "PID"; the thesis' own gains have
    none): with it the centring is a damped second-order high-pass on the force the actuator delivers,
    instead of an undamped magnet suspension that reverses the delivered force below its frequency.
    """

    kp_hu: float
    ki_hu: float
    kp_mm: float
    ki_mm: float
    kd_mm: float = 0.0

    def __post_init__(self) -> None:
        _require_gains({name: getattr(self, name) for name in ("kp_hu", "ki_hu", "kp_mm", "ki_mm", "kd_mm")},
                       "controller gain ", "")

    @classmethod
    def from_thesis(cls, kp_hu: float, ki_hu: float, kp_mm: float, ki_mm: float, kd_mm: float = 0.0) -> "PIGains":
        """Gains as the thesis prints them (error in um -> current in A; integral per um s; derivative per
        um/s); a bad one is refused in those units, as it was given."""
        _require_gains({"KP_HU": kp_hu, "KI_HU": ki_hu, "KP_MM": kp_mm, "KI_MM": ki_mm, "KD_MM": kd_mm}, "",
                       " (in the thesis' um units, as given)")
        return cls(kp_hu / _UM, ki_hu / _UM, kp_mm / _UM, ki_mm / _UM, kd_mm / _UM)


#: section 4.2.1: K_P,HU = 0.006, K_I,HU = 0.025, K_P,MM = 0.0002, K_I,MM = 0 (um -> A)
THESIS_GAINS = PIGains.from_thesis(*THESIS_PI_GAINS_UM)


class DoublePI:
    """Hand-unit PI + moving-mass PI (the thesis' "PID" baseline), per axis, with anti-windup and the stroke
    governor of :mod:`controllers.stroke` (the command is clipped into the band that can still brake the magnet
    before its end stops, then to the current limit).

    The law has two parts: the suppression (everything that acts for the hand unit: here its PI) and the
    magnet's centring (the moving-mass PI). The authority gain of :mod:`controllers.stroke` scales the
    suppression while the magnet runs out of stroke: the command is ``kappa * suppression + centring``.

    Parameters
    ----------
    dt : float
        Sample period [s].
    n_axes : int
    gains : PIGains
        SI gains (default: the thesis').
    derivative_hz : float
        Corner of the first-order low-pass on the moving-mass velocity that ``kd_mm`` acts on [Hz] (the
        encoder's 1.25 um counts, differenced at 10 kHz, are 12.5 mm/s steps).
    hu_force_per_amp : float
        Force on the hand unit per coil ampere [N/A] (``-6.8`` for the twin's inertial actuator).
    current_limit_a : float
        Saturation of the coil current [A] (33 N / 6.8 N/A).
    stroke_m, moving_mass_kg : float
        The magnet's half-stroke [m] and mass [kg], for the governor.
    governor : GovernorSettings or None
        The stroke governor's settings; None runs the law ungoverned (the thesis' recipe as printed has no
        protection; a magnet then strikes its stops).
    authority : AuthoritySettings or None
        The authority gain's settings; None (the law as written, as the thesis' recipes run) keeps the
        suppression at full gain. It reads the governor's curve, so an ungoverned law has none.
    """

    def __init__(self, dt: float, n_axes: int = 1, gains: PIGains = THESIS_GAINS, *,
                 derivative_hz: float = 100.0, hu_force_per_amp: float = -CONTROL_FORCE_CONSTANT_N_PER_A,
                 current_limit_a: float = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A,
                 stroke_m: float = CONTROL_STROKE_M, moving_mass_kg: float = CONTROL_MOVING_MASS_KG,
                 governor: GovernorSettings | None = GovernorSettings(),
                 authority: AuthoritySettings | None = None):
        if not dt > 0 or n_axes < 1 or current_limit_a <= 0 or hu_force_per_amp == 0:
            raise ValueError("DoublePI needs dt > 0, n_axes >= 1, a positive current limit, non-zero force sign")
        if not 0 < derivative_hz < 0.5 / dt:
            raise ValueError(f"derivative corner {derivative_hz} Hz must be in (0, Nyquist)")
        if not (stroke_m > 0 and moving_mass_kg > 0):
            raise ValueError(f"DoublePI needs a positive stroke and magnet mass, got {stroke_m} m, {moving_mass_kg} kg")
        self.dt, self.n_axes, self.gains = float(dt), int(n_axes), gains
        self.derivative_hz = float(derivative_hz)
        self.alpha = float(np.exp(-2 * np.pi * derivative_hz * dt))  # velocity low-pass pole
        self.hu_force_per_amp = float(hu_force_per_amp)
        self.hu_sign = float(np.sign(hu_force_per_amp))
        self.limit = float(current_limit_a)
        self.stroke, self.moving_mass_kg = float(stroke_m), float(moving_mass_kg)
        self.governor = None if governor is None else StrokeGovernor(
            self.dt, stroke_m=self.stroke, moving_mass_kg=self.moving_mass_kg,
            force_per_amp=abs(self.hu_force_per_amp), limit_a=self.limit, settings=governor)
        self.authority = None if (self.governor is None or authority is None) else AuthorityGain(
            self.dt, self.governor, authority)
        self.reset(1)

    def reset(self, batch: int = 1) -> None:
        self.int_hu = np.zeros((batch, self.n_axes))
        self.int_mm = np.zeros((batch, self.n_axes))
        self.saturated = np.zeros((batch, self.n_axes), dtype=bool)
        self.last_mm = np.zeros((batch, self.n_axes))
        self.vel_mm = np.zeros((batch, self.n_axes))  # filtered moving-mass velocity [m/s]
        self._fresh = True  # the first reading after a reset starts the velocity filter (in :meth:`command`)
        if self.governor is not None:
            self.governor.reset(batch, self.n_axes)
        if self.authority is not None:
            self.authority.reset(batch, self.n_axes)

    def pi_current(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """Unsaturated PI current [A] for errors ``r - x`` with ``r = 0`` (:meth:`pi_parts` summed)."""
        hu, mm = self.pi_parts(x_hu, x_mm)
        return hu + mm

    def pi_parts(self, x_hu: np.ndarray, x_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The hand unit's and the magnet's PI currents [A] for errors ``r - x`` with ``r = 0``; the integrators
        are frozen while the last output was saturated (conditional-integration anti-windup)."""
        g = self.gains
        e_hu, e_mm = -np.asarray(x_hu), -np.asarray(x_mm)
        grow = ~self.saturated
        self.int_hu += np.where(grow, e_hu, 0.0) * self.dt
        self.int_mm += np.where(grow, e_mm, 0.0) * self.dt
        x_mm = np.asarray(x_mm)
        self.vel_mm *= self.alpha
        self.vel_mm += (1.0 - self.alpha) * (x_mm - self.last_mm) / self.dt
        self.last_mm[...] = x_mm
        # the hand unit is pushed by the reaction (hu_sign), the magnet by the coil force itself
        return (self.hu_sign * (g.kp_hu * e_hu + g.ki_hu * self.int_hu),
                g.kp_mm * e_mm + g.ki_mm * self.int_mm - g.kd_mm * self.vel_mm)

    def _law(self, x_hu: np.ndarray, x_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """This sample's suppression and centring currents [A] (both unbounded)."""
        return self.pi_parts(x_hu, x_mm)

    def command(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """The law's command [A] before the governor: ``kappa * suppression + centring``, the authority gain
        advanced by this sample (after :meth:`_law` has updated the magnet's velocity estimate). The first
        reading after a reset is where the velocity filter starts (a magnet resting off centre is not a step)."""
        if self._fresh:
            self.last_mm[...] = x_mm
            self._fresh = False
        suppress, centre = self._law(x_hu, x_mm)
        if self.authority is None:
            return suppress + centre
        return self.authority(x_mm, self.vel_mm) * suppress + centre

    def bound(self, current: np.ndarray, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """``current`` [A] through the stroke governor (after the law (:meth:`pi_parts`) has updated the magnet's
        velocity estimate for this sample), then the current limit; the integrators freeze next sample if
        either changed it."""
        out = current if self.governor is None else self.governor(current, x_hu, x_mm, self.vel_mm)
        out = np.clip(out, -self.limit, self.limit)
        self.saturated = out != current
        return out

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        return self.bound(self.command(x_hu, x_mm), x_hu, x_mm)

    def linear_step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """:meth:`step` without saturation, stroke governor and authority gain (the linear law, for stability
        analysis)."""
        suppress, centre = self._law(x_hu, x_mm)
        return suppress + centre

    def _state(self) -> list[np.ndarray]:
        return [self.int_hu, self.int_mm, self.last_mm, self.vel_mm]


class DOBC(DoublePI):
    """Disturbance observer + double PI + the previous control effort (Figure 4-2), per axis.

    The observer (SOS of :func:`controllers.observer.discretize`, input hand-unit displacement [m], output
    the total force on the hand unit [N]) sees the disturbance plus the control force; the control force
    of the previous sample is subtracted -- through the observer's own low-pass ``Q`` when ``q_sos`` is
    given (the textbook DOB, consistent in phase), or as is (the thesis' Figure 4-2) -- and the actuator
    is asked for the opposite of what is left, plus the double PI; the sum goes through the stroke governor
    (:class:`DoublePI`) and the current limit, and the control force actually commanded is what the next
    sample subtracts.

    Parameters
    ----------
    observer_sos : ndarray
        ``(n_sections, 6)`` discrete observer, [N per m] of hand-unit displacement (one per axis: same SOS).
    q_sos : ndarray, optional
        The observer's low-pass ``Q`` discretized the same way; None: the thesis' unfiltered subtraction.
    **kw
        :class:`DoublePI`'s keywords (actuator, stroke, governor, derivative corner).
    """

    def __init__(self, dt: float, observer_sos: np.ndarray, n_axes: int = 1, gains: PIGains = THESIS_GAINS, *,
                 q_sos: np.ndarray | None = None, **kw):
        self.observer = SOSBank(observer_sos)
        self.q = SOSBank(q_sos) if q_sos is not None else None
        super().__init__(dt, n_axes, gains, **kw)

    def reset(self, batch: int = 1) -> None:
        super().reset(batch)
        self.observer.reset(batch, self.n_axes)
        if self.q is not None:
            self.q.reset(batch, self.n_axes)
        self.prev_force = np.zeros((batch, self.n_axes))  # control force on the hand unit last sample [N]

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        current = self.bound(self.command(x_hu, x_mm), x_hu, x_mm)
        self.prev_force = current * self.hu_force_per_amp
        return current

    def linear_step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """:meth:`step` without saturation, stroke governor and authority gain (the linear law, for stability
        analysis)."""
        suppress, centre = self._law(x_hu, x_mm)
        current = suppress + centre
        self.prev_force = current * self.hu_force_per_amp
        return current

    def _law(self, x_hu: np.ndarray, x_mm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The cancellation plus the hand unit's PI (the suppression), and the magnet's PI [A]."""
        total = self.observer.step(x_hu)  # disturbance + control force, as the hand unit felt them
        disturbance = total - (self.prev_force if self.q is None else self.q.step(self.prev_force))
        hu, mm = self.pi_parts(x_hu, x_mm)
        return -disturbance / self.hu_force_per_amp + hu, mm

    def _state(self) -> list[np.ndarray]:
        return super()._state() + [self.observer.z, self.prev_force] + ([self.q.z] if self.q is not None else [])


def state_space(ctl: DoublePI) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One axis of ``ctl``'s linear law as ``x[k+1] = A x + B u``, ``i = C x + D u``, ``u = [x_hu, x_mm]`` [m],
    ``i`` [A] (saturation and stroke governor left out).

    Read off the law itself: the law is linear in its state and inputs, so each column is its response to
    one unit state or input (no second derivation of the equations to drift from the code).
    """
    ctl = copy.deepcopy(ctl)
    ctl.n_axes = 1
    ctl.reset(1)
    parts = ctl._state()
    sizes = [p.size for p in parts]
    n = int(sum(sizes))

    def run(x0: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, float]:
        ctl.reset(1)
        parts = ctl._state()
        offset = 0
        for p, k in zip(parts, sizes):
            p.reshape(-1)[:] = x0[offset:offset + k]
            offset += k
        out = float(ctl.linear_step(np.array([[u[0]]]), np.array([[u[1]]]))[0, 0])
        return np.concatenate([p.reshape(-1) for p in ctl._state()]), out

    A, B, C, D = np.zeros((n, n)), np.zeros((n, 2)), np.zeros((1, n)), np.zeros((1, 2))
    for j in range(n):
        A[:, j], C[0, j] = run(np.eye(n)[j], np.zeros(2))
    for j in range(2):
        B[:, j], D[0, j] = run(np.zeros(n), np.eye(2)[j])
    return A, B, C, D


def linear_system(ctl: DoublePI) -> control.StateSpace:
    """One axis of ``ctl``'s linear law (:func:`state_space`) as a discrete ``control.StateSpace``, sample
    period ``ctl.dt`` [s]: inputs ``x_hu``, ``x_mm`` [m], output ``i`` [A] (saturation, stroke governor and
    authority gain left out). For python-control's analysis: ``control.bode_plot``, ``control.feedback``,
    ``control.tf(...)``."""
    A, B, C, D = state_space(ctl)
    return control.ss(A, B, C, D, ctl.dt, inputs=["x_hu", "x_mm"], outputs=["i"], name=type(ctl).__name__)
