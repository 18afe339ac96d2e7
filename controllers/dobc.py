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

import numpy as np

from controllers.constants import (
    CONTROL_FORCE_CONSTANT_N_PER_A,
    CONTROL_MOVING_MASS_KG,
    CONTROL_PEAK_FORCE_N,
    CONTROL_STROKE_M,
    THESIS_PI_GAINS_UM,
)

_UM = 1e-6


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
        for name in ("kp_hu", "ki_hu", "kp_mm", "ki_mm", "kd_mm"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"controller gain {name} = {v!r} must be finite and >= 0")

    @classmethod
    def from_thesis(cls, kp_hu: float, ki_hu: float, kp_mm: float, ki_mm: float, kd_mm: float = 0.0) -> "PIGains":
        """Gains as the thesis prints them (error in um -> current in A; integral per um s; derivative per
        um/s)."""
        return cls(kp_hu / _UM, ki_hu / _UM, kp_mm / _UM, ki_mm / _UM, kd_mm / _UM)


#: section 4.2.1: K_P,HU = 0.006, K_I,HU = 0.025, K_P,MM = 0.0002, K_I,MM = 0 (um -> A)
THESIS_GAINS = PIGains.from_thesis(*THESIS_PI_GAINS_UM)


class SOSBank:
    """Second-order sections run on a (batch, channels) state, transposed direct form II, no allocation."""

    def __init__(self, sos: np.ndarray):
        self.sos = np.atleast_2d(np.asarray(sos, dtype=float))
        self.z = np.zeros((0, 0, 0, 2))

    def reset(self, batch: int, channels: int) -> None:
        self.z = np.zeros((len(self.sos), batch, channels, 2))
        self._y = np.zeros((batch, channels))
        self._x = np.zeros((batch, channels))

    def step(self, x: np.ndarray) -> np.ndarray:
        """Filter one sample ``x`` (batch, channels); returns the output (a view, valid until next call)."""
        xin, y = self._x, self._y
        xin[...] = x
        for s, (b0, b1, b2, _, a1, a2) in enumerate(self.sos):
            z = self.z[s]
            np.multiply(b0, xin, out=y)
            y += z[..., 0]
            z[..., 0] = b1 * xin - a1 * y + z[..., 1]
            z[..., 1] = b2 * xin - a2 * y
            xin[...] = y
        return y


class DoublePI:
    """Hand-unit PI + moving-mass PI (the thesis' "PID" baseline), per axis, with anti-windup.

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
    """

    def __init__(self, dt: float, n_axes: int = 1, gains: PIGains = THESIS_GAINS, *,
                 derivative_hz: float = 100.0, hu_force_per_amp: float = -CONTROL_FORCE_CONSTANT_N_PER_A,
                 current_limit_a: float = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A):
        if not dt > 0 or n_axes < 1 or current_limit_a <= 0 or hu_force_per_amp == 0:
            raise ValueError("DoublePI needs dt > 0, n_axes >= 1, a positive current limit, non-zero force sign")
        if not 0 < derivative_hz < 0.5 / dt:
            raise ValueError(f"derivative corner {derivative_hz} Hz must be in (0, Nyquist)")
        self.dt, self.n_axes, self.gains = float(dt), int(n_axes), gains
        self.derivative_hz = float(derivative_hz)
        self.alpha = float(np.exp(-2 * np.pi * derivative_hz * dt))  # velocity low-pass pole
        self.hu_sign = float(np.sign(hu_force_per_amp))
        self.limit = float(current_limit_a)
        self.reset(1)

    def reset(self, batch: int = 1) -> None:
        self.int_hu = np.zeros((batch, self.n_axes))
        self.int_mm = np.zeros((batch, self.n_axes))
        self.saturated = np.zeros((batch, self.n_axes), dtype=bool)
        self.last_mm = np.zeros((batch, self.n_axes))
        self.vel_mm = np.zeros((batch, self.n_axes))  # filtered moving-mass velocity [m/s]

    def pi_current(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """Unsaturated PI current [A] for errors ``r - x`` with ``r = 0``; the integrators are frozen while
        the last output was saturated (conditional-integration anti-windup)."""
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
        return (self.hu_sign * (g.kp_hu * e_hu + g.ki_hu * self.int_hu)
                + (g.kp_mm * e_mm + g.ki_mm * self.int_mm - g.kd_mm * self.vel_mm))

    def saturate(self, current: np.ndarray) -> np.ndarray:
        out = np.clip(current, -self.limit, self.limit)
        self.saturated = out != current
        return out

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        return self.saturate(self.pi_current(x_hu, x_mm))

    def linear_step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """:meth:`step` without saturation and stroke protection (the linear law, for stability analysis)."""
        return self.pi_current(x_hu, x_mm)

    def _state(self) -> list[np.ndarray]:
        return [self.int_hu, self.int_mm, self.last_mm, self.vel_mm]


class DOBC(DoublePI):
    """Disturbance observer + double PI + the previous control effort (Figure 4-2), per axis.

    The observer (SOS of :func:`controllers.observer.discretize`, input hand-unit displacement [m], output
    the total force on the hand unit [N]) sees the disturbance plus the control force; the control force
    of the previous sample is subtracted -- through the observer's own low-pass ``Q`` when ``q_sos`` is
    given (the textbook DOB, consistent in phase), or as is (the thesis' Figure 4-2) -- and the actuator
    is asked for the opposite of what is left, plus the double PI. Stroke protection: near the end stops
    (beyond ``stroke_guard`` of the stroke) a command that would drive the magnet further out is faded to
    zero, and a magnet moving outward faster than it can be stopped in the room left (braking at
    ``brake_fraction`` of the peak force) is braked: twice the current that stops it in time is blended in
    as the deceleration it needs grows from half the brake's to all of it.

    Parameters
    ----------
    observer_sos : ndarray
        ``(n_sections, 6)`` discrete observer, [N per m] of hand-unit displacement (one per axis: same SOS).
    q_sos : ndarray, optional
        The observer's low-pass ``Q`` discretized the same way; None: the thesis' unfiltered subtraction.
    stroke_m, stroke_guard : float
        Magnet stroke [m] and the fraction of it where protection starts.
    moving_mass_kg, brake_fraction : float
        Magnet mass [kg] and the share of the peak force counted on for braking it.
    """

    def __init__(self, dt: float, observer_sos: np.ndarray, n_axes: int = 1, gains: PIGains = THESIS_GAINS, *,
                 q_sos: np.ndarray | None = None, hu_force_per_amp: float = -CONTROL_FORCE_CONSTANT_N_PER_A,
                 current_limit_a: float = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A,
                 stroke_m: float = CONTROL_STROKE_M, stroke_guard: float = 0.8,
                 moving_mass_kg: float = CONTROL_MOVING_MASS_KG, brake_fraction: float = 0.5,
                 derivative_hz: float = 100.0):
        self.observer = SOSBank(observer_sos)
        self.q = SOSBank(q_sos) if q_sos is not None else None
        self.hu_force_per_amp = float(hu_force_per_amp)
        self.stroke, self.guard = float(stroke_m), float(stroke_guard)
        if not (moving_mass_kg > 0 and 0 < brake_fraction <= 1):
            raise ValueError("DOBC needs a positive moving mass and a brake fraction in (0, 1]")
        super().__init__(dt, n_axes, gains, derivative_hz=derivative_hz, hu_force_per_amp=hu_force_per_amp,
                         current_limit_a=current_limit_a)
        # deceleration the brake counts on [m/s^2]: the coil pushes the magnet with |gear| N/A
        self.brake_mps2 = float(brake_fraction * self.limit * abs(hu_force_per_amp) / moving_mass_kg)
        self.amps_per_mps2 = float(moving_mass_kg / abs(hu_force_per_amp))

    def reset(self, batch: int = 1) -> None:
        super().reset(batch)
        self.observer.reset(batch, self.n_axes)
        if self.q is not None:
            self.q.reset(batch, self.n_axes)
        self.prev_force = np.zeros((batch, self.n_axes))  # control force on the hand unit last sample [N]

    def step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        current = self._law(x_hu, x_mm)
        current = self.saturate(self._protect_stroke(current, np.asarray(x_mm)))
        self.prev_force = current * self.hu_force_per_amp
        return current

    def linear_step(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        """:meth:`step` without saturation and stroke protection (the linear law, for stability analysis)."""
        current = self._law(x_hu, x_mm)
        self.prev_force = current * self.hu_force_per_amp
        return current

    def _law(self, x_hu: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        total = self.observer.step(x_hu)  # disturbance + control force, as the hand unit felt them
        disturbance = total - (self.prev_force if self.q is None else self.q.step(self.prev_force))
        return -disturbance / self.hu_force_per_amp + self.pi_current(x_hu, x_mm)

    def _state(self) -> list[np.ndarray]:
        return super()._state() + [self.observer.z, self.prev_force] + ([self.q.z] if self.q is not None else [])

    def _protect_stroke(self, current: np.ndarray, x_mm: np.ndarray) -> np.ndarray:
        return protect_stroke(current, x_mm, self.vel_mm, stroke_m=self.stroke, guard=self.guard,
                              brake_mps2=self.brake_mps2, amps_per_mps2=self.amps_per_mps2, limit_a=self.limit)


def protect_stroke(current: np.ndarray, x_mm: np.ndarray, v_mm: np.ndarray, *, stroke_m: float, guard: float,
                   brake_mps2: float, amps_per_mps2: float, limit_a: float) -> np.ndarray:
    """The DOBC's stroke protection (class docstring) on a command ``current`` [A], for a magnet at ``x_mm``
    [m] moving at ``v_mm`` [m/s]: outward commands faded beyond ``guard`` of the stroke, and a brake blended
    in when the magnet could not stop in the room left at half of ``brake_mps2``."""
    # the coil pushes the magnet with +gear * i: outward when sign(i) == sign(x_mm)
    outward = np.sign(current) == np.sign(x_mm)
    room = np.clip((stroke_m - np.abs(x_mm)) / ((1 - guard) * stroke_m), 0.0, 1.0)
    out = np.where(outward, current * room, current)
    # a magnet moving outward needs v^2 / (2 room) to stop before the end stop: blend in twice that
    # braking current as the need grows from half the brake deceleration to all of it
    away = np.sign(v_mm) == np.sign(x_mm)
    need = np.where(away, v_mm * v_mm / (2.0 * np.maximum(stroke_m - np.abs(x_mm), 1e-6)), 0.0)
    w = np.clip(need / (0.5 * brake_mps2) - 1.0, 0.0, 1.0)
    brake = -np.sign(x_mm) * np.minimum(limit_a, 2.0 * need * amps_per_mps2)
    return out + w * (brake - out)


def state_space(ctl: DoublePI) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One axis of ``ctl``'s linear law as ``x[k+1] = A x + B u``, ``i = C x + D u``, ``u = [x_hu, x_mm]`` [m],
    ``i`` [A] (saturation and stroke protection left out).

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
