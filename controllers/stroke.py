"""A stroke governor for an inertial actuator: the magnet is braked in time before its end stops, by construction.

A magnet of mass ``m`` on a stroke of ``+-S`` inside a housing that accelerates at most ``A`` [m/s^2] can
always be stopped relative to the housing at ``F_max / m - A`` (the coil's full force less the worst the
housing can do to it). The curve is drawn for a share ``beta`` of that, ``a_b = beta (F_max / m - A)``: a
magnet kept below it is stopped early and gently, not with a 33 N knock on the hand unit that rings the FOUP on
its clamp. Moving towards the stop on side ``sigma`` (+1 or -1) at ``w = sigma * v`` with room
``r = S_g - sigma * x`` left before the governed limit ``S_g = S - margin``, it stops in time as long as

    w <= w_max(r) = sqrt(2 a_b r)                                   (the braking curve)

The governor keeps every state below that curve on both sides: the coil may accelerate the magnet towards a
stop at most at

    dw/dt <= lam (w_max - w) - a_b max(w, 0) / w_max

(approach the curve at rate ``lam``; on the curve, follow it down at ``-a_b``; beyond it, brake with all there
is). With the housing's worst ``A`` counted against it, the command is limited to
``sigma * i <= m (dw/dt_max - A) / gear``. On the curve that bound is ``-m (a_b + A) / gear`` (the full current
backwards at ``beta = 1``), beyond it the full current backwards: the brake is always within the current
limit, whatever the controller asked for. A command inside the admissible band passes unchanged, so away from
the stops and at moderate speeds the governor is invisible. When ``A`` nears the coil's own acceleration the two
sides' bands can exclude each other; then the stop the magnet would reach first keeps its bound
(:meth:`StrokeGovernor.clip`).

``A`` is not a constant the governor must guess: a housing shaken at full actuation current can accelerate
harder than the coil can push its magnet (measured on the twin's ``foup_xy`` under a 10 A chirp: 35 m/s^2
against the coil's 33). ``A`` follows the housing's measured acceleration -- the hand-unit reading through a
filtered double differentiator, its peak held and let decay -- times a safety factor over a floor, capped
at :data:`MOST_OF_THE_COIL` of the coil. When the housing shakes as hard as the coil can push, the curve
shrinks to the centre and the magnet is held there, riding with the housing: the controller gives up
suppression rather than strike a stop.

:class:`AuthorityGain` is the governor's companion for the controller itself: where the magnet's stopping
point on that curve passes a share of the stroke, it scales the controller's suppression (everything but the
magnet's centring) down, fast, and lets it back over seconds. A controller that has run out of stroke then
stops fighting a disturbance it has no authority over instead of being braked at the governor's edge.

What it counts on: the housing's acceleration stays within ``A`` while a magnet is braked, and the readings
(position, filtered velocity) are good to ``margin``; the magnet's own suspension and bearing damping, which
push it back towards the centre, are left out (they only help). A housing shock far beyond ``A`` within one
velocity-filter time -- an actuation coil slamming its own end stop -- is an impulse the curve cannot see
coming; the margin absorbs what it can.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from controllers.discrete import SOSBank

#: the housing acceleration the curve counts on never exceeds this share of the coil's own: 5 % of the coil's
#: force is always left to brake with
MOST_OF_THE_COIL = 0.95


@dataclass(frozen=True)
class GovernorSettings:
    """How the stroke governor reads the housing and how close it lets the magnet come (SI).

    Attributes
    ----------
    housing_floor_mps2 : float
        The housing acceleration counted on when the housing is still [m/s^2] (never more than
        :data:`MOST_OF_THE_COIL` of the coil's: a weak coil brakes with what it has).
    housing_gain : float
        Safety factor on the housing's measured acceleration envelope (measured on ``foup_xy``'s 10 A chirp with a
        twin DOBC: with a 5 m/s^2 floor 1.2 left 2 end-stop hits and 1.6 one; with 3 m/s^2, 2.0 none).
    envelope_s : float
        Decay time of the envelope's peak hold [s].
    sense_hz : float
        Corner of the double differentiator that reads the housing's acceleration off its position [Hz]
        (``s^2 w^2 / (s + w)^2``: the encoder's 1.25 um counts are 125 m/s^2 as a raw second difference at 10 kHz).
    margin_m : float
        Room kept free before each end stop [m] (encoder rounding, velocity-filter lag, the loop's delay).
    rate_hz : float
        How fast a state may approach the braking curve, ``lam = 2 pi rate_hz`` [Hz].
    brake_share : float
        The share ``beta`` of the coil's braking authority the curve is drawn for, in (0, 1] (1: brake at the
        last moment with all there is; chosen on the tuning seeds, docs/stroke_governor.md).
    """

    housing_floor_mps2: float = 3.0
    housing_gain: float = 2.0
    envelope_s: float = 0.5
    sense_hz: float = 100.0
    margin_m: float = 0.5e-3
    rate_hz: float = 50.0
    brake_share: float = 0.25

    def __post_init__(self) -> None:
        for name in ("housing_floor_mps2", "housing_gain", "margin_m"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"stroke governor {name} = {v!r} must be finite and >= 0")
        for name in ("envelope_s", "sense_hz", "rate_hz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"stroke governor {name} = {v!r} must be finite and > 0")
        if not (np.isfinite(self.brake_share) and 0 < self.brake_share <= 1):
            raise ValueError(f"stroke governor brake_share = {self.brake_share!r} must be in (0, 1]")


def housing_sos(dt: float, sense_hz: float) -> np.ndarray:
    """The housing-acceleration reader ``s^2 w^2 / (s + w)^2`` (``w = 2 pi sense_hz``) by Tustin at ``dt`` [s],
    one second-order section ``(1, 6)``: position [m] in, acceleration [m/s^2] out."""
    if not 0 < sense_hz < 0.5 / dt:
        raise ValueError(f"stroke governor sense_hz = {sense_hz!r} must be in (0, Nyquist = {0.5 / dt:g} Hz)")
    w = 2.0 * np.pi * sense_hz
    b, a = signal.bilinear([w * w, 0.0, 0.0], [1.0, 2.0 * w, w * w], fs=1.0 / dt)
    return signal.tf2sos(b, a)


class StrokeGovernor:
    """The admissible current band of each axis' magnet (module docstring), with its reading of the housing.

    Parameters
    ----------
    dt : float
        Sample period [s].
    stroke_m : float
        Half-stroke, centre to end stop [m].
    moving_mass_kg : float
        The magnet [kg].
    force_per_amp : float
        Force on the magnet per coil ampere [N/A] (magnitude: the magnet is pushed with ``+force_per_amp * i``).
    limit_a : float
        The coil's current limit [A].
    settings : GovernorSettings
    """

    def __init__(self, dt: float, *, stroke_m: float, moving_mass_kg: float, force_per_amp: float, limit_a: float,
                 settings: GovernorSettings = GovernorSettings()):
        for name, v in (("dt", dt), ("stroke_m", stroke_m), ("moving_mass_kg", moving_mass_kg),
                        ("force_per_amp", force_per_amp), ("limit_a", limit_a)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"stroke governor {name} = {v!r} must be finite and > 0")
        if settings.margin_m >= stroke_m:
            raise ValueError(f"stroke governor margin_m = {settings.margin_m!r} must be below the stroke {stroke_m} m")
        self.dt, self.stroke_m, self.settings = float(dt), float(stroke_m), settings
        self.moving_mass_kg, self.force_per_amp, self.limit_a = float(moving_mass_kg), float(force_per_amp), float(
            limit_a)
        self.coil_acc_mps2 = self.force_per_amp * self.limit_a / self.moving_mass_kg
        self.housing_cap_mps2 = MOST_OF_THE_COIL * self.coil_acc_mps2
        self.governed_stroke_m = self.stroke_m - settings.margin_m
        self.decay = float(np.exp(-self.dt / settings.envelope_s))
        self.reader = SOSBank(housing_sos(self.dt, settings.sense_hz))
        self.reset(1, 1)

    def reset(self, batch: int, n_axes: int) -> None:
        self.reader.reset(batch, n_axes)
        self.envelope = np.zeros((batch, n_axes))  # peak-held housing acceleration [m/s^2]
        self.housing_acc = np.full((batch, n_axes), min(self.settings.housing_floor_mps2, self.housing_cap_mps2))

    def read_housing(self, x_hu: np.ndarray) -> np.ndarray:
        """Advance the housing reading by one hand-unit sample ``x_hu`` [m]; the acceleration bound ``A`` now
        counted on [m/s^2] (a view, valid until the next call)."""
        acc = self.reader.step(x_hu)
        np.maximum(np.abs(acc), self.envelope * self.decay, out=self.envelope)
        self.housing_bound(self.envelope, out=self.housing_acc)
        return self.housing_acc

    def housing_bound(self, envelope_mps2, out: np.ndarray | None = None) -> np.ndarray:
        """The housing acceleration bound ``A`` counted on: the floor plus the gain times the envelope, at most
        the cap.

        Parameters
        ----------
        envelope_mps2 : array_like
            The housing reader's envelope [m/s^2].
        out : ndarray, optional
            Where to write the bound (same shape).

        Returns
        -------
        ndarray
            ``A`` [m/s^2], ``out`` if given.
        """
        s = self.settings
        return np.minimum(s.housing_floor_mps2 + s.housing_gain * np.asarray(envelope_mps2), self.housing_cap_mps2,
                          out=out)

    def band(self, x_m: np.ndarray, v_mps: np.ndarray, housing_acc_mps2) -> tuple[np.ndarray, np.ndarray]:
        """The admissible current ``(low, high)`` [A] for magnets at ``x_m`` [m] moving at ``v_mps`` [m/s] in
        housings accelerating at most ``housing_acc_mps2`` [m/s^2] (matching shapes), within the current limit."""
        x, v = np.asarray(x_m, dtype=float), np.asarray(v_mps, dtype=float)
        a = np.asarray(housing_acc_mps2, dtype=float)
        high = self._side(x, v, a)  # towards +S: i <= high
        low = -self._side(-x, -v, a)  # towards -S: -i <= -low
        return np.maximum(low, -self.limit_a), np.minimum(high, self.limit_a)

    def curve_deceleration(self, housing_acc_mps2) -> np.ndarray:
        """The braking curve's ``a_b = beta (F_max / m - A)`` [m/s^2] for the housing bound ``A`` [m/s^2]."""
        return self.settings.brake_share * (self.coil_acc_mps2 - housing_acc_mps2)

    def _side(self, x: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The largest current [A] towards the stop at ``+S`` for states ``(x, v)`` and housing bound ``a``."""
        a_b = self.curve_deceleration(a)
        room = np.maximum(self.governed_stroke_m - x, 0.0)
        w_max = np.sqrt(2.0 * a_b * room)
        outward = np.maximum(v, 0.0)
        # on the curve the second term is a_b; beyond it (or with no room left) any outward speed asks for the
        # full brake
        follow = np.where(outward < w_max, a_b * outward / np.maximum(w_max, 1e-12), np.where(outward > 0.0, np.inf, 0.0))
        dw_max = 2.0 * np.pi * self.settings.rate_hz * (w_max - v) - follow
        return np.maximum(self.moving_mass_kg * (dw_max - a) / self.force_per_amp, -self.limit_a)

    def __call__(self, current_a: np.ndarray, x_hu: np.ndarray, x_mm: np.ndarray, v_mm: np.ndarray) -> np.ndarray:
        """Read the housing off ``x_hu`` [m], then :meth:`clip` ``current_a`` [A] for magnets at ``x_mm`` [m]
        moving at ``v_mm`` [m/s]."""
        return self.clip(current_a, x_mm, v_mm, self.read_housing(x_hu))

    def clip(self, current_a, x_m, v_mps, housing_acc_mps2) -> np.ndarray:
        """``current_a`` [A] clipped into :meth:`band` for magnets at ``x_m`` [m] moving at ``v_mps`` [m/s] in
        housings accelerating at most ``housing_acc_mps2`` [m/s^2] (matching shapes).

        Where the band is empty -- with the housing's worst case counted against both sides, no single current
        meets both sides' bounds -- the stop the magnet would reach first if braked along the curve now wins:
        that side's bound is kept and the other's given up (the stopping point ``x + v |v| / (2 a_b)`` on the
        plus side: the upper bound, else the lower)."""
        low, high = self.band(x_m, v_mps, housing_acc_mps2)
        out = np.minimum(np.maximum(current_a, low), high)
        empty = low > high
        if np.any(empty):
            x, v = np.asarray(x_m, dtype=float), np.asarray(v_mps, dtype=float)
            a_b = self.curve_deceleration(np.asarray(housing_acc_mps2, dtype=float))
            plus = x + v * np.abs(v) / (2.0 * a_b) >= 0.0
            out = np.where(empty, np.where(plus, high, low), out)
        return out

    def parameters(self) -> np.ndarray:
        """The governor as numbers for a compiled loop: ``[floor, gain, decay, cap, coil_acc, S_g, lam, m, gear,
        limit, beta]`` then the reader's section ``b0 b1 b2 a0 a1 a2``."""
        s = self.settings
        head = [s.housing_floor_mps2, s.housing_gain, self.decay, self.housing_cap_mps2, self.coil_acc_mps2,
                self.governed_stroke_m, 2.0 * np.pi * s.rate_hz, self.moving_mass_kg, self.force_per_amp,
                self.limit_a, s.brake_share]
        return np.concatenate([np.array(head, dtype=float), self.reader.sos.ravel()])


@dataclass(frozen=True)
class AuthoritySettings:
    """When and how fast :class:`AuthorityGain` backs a controller off (SI).

    Attributes
    ----------
    usage_on : float
        The share of the governed stroke the magnet's stopping point may reach before the gain falls, in (0, 1].
    attack_s : float
        The gain falls at ``(usage - usage_on) / attack_s`` per second [s].
    release_s : float
        The gain comes back from 0 to 1 in this time [s], at a constant rate.
    """

    usage_on: float = 0.6
    attack_s: float = 0.05
    release_s: float = 2.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.usage_on) and 0 < self.usage_on <= 1):
            raise ValueError(f"authority gain usage_on = {self.usage_on!r} must be in (0, 1]")
        for name in ("attack_s", "release_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"authority gain {name} = {v!r} must be finite and > 0")


class AuthorityGain:
    """A gain ``kappa`` in [0, 1] per axis on a controller's suppression, from the magnet's stroke usage.

    The usage is where the magnet would stop if braked along ``governor``'s curve now, as a share of the governed
    stroke: ``rho = (|x| + w^2 / (2 a_b)) / S_g`` with ``w`` its outward speed and ``a_b`` the curve's
    deceleration for the housing acceleration the governor last read. While ``rho > usage_on`` the gain falls
    by ``(rho - usage_on) dt / attack_s`` each sample (to no less than 0); otherwise it rises by
    ``dt / release_s`` (to no more than 1). The controller asks for ``kappa * suppression + centring``.

    Parameters
    ----------
    dt : float
        Sample period [s].
    governor : StrokeGovernor
        The governor whose curve and housing reading define the usage.
    settings : AuthoritySettings
    """

    def __init__(self, dt: float, governor: StrokeGovernor, settings: AuthoritySettings = AuthoritySettings()):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"authority gain dt = {dt!r} must be finite and > 0")
        self.dt, self.governor, self.settings = float(dt), governor, settings
        self.attack = self.dt / settings.attack_s
        self.release = self.dt / settings.release_s
        self.reset(1, 1)

    def reset(self, batch: int, n_axes: int) -> None:
        self.kappa = np.ones((batch, n_axes))

    def usage(self, x_m: np.ndarray, v_mps: np.ndarray) -> np.ndarray:
        """The stroke usage ``rho`` of magnets at ``x_m`` [m] moving at ``v_mps`` [m/s] (matching the gain's shape)."""
        g = self.governor
        a_b = g.curve_deceleration(g.housing_acc)
        x, v = np.asarray(x_m, dtype=float), np.asarray(v_mps, dtype=float)
        stop = np.where(v * x > 0.0, v * v / (2.0 * a_b), 0.0)
        return (np.abs(x) + stop) / g.governed_stroke_m

    def __call__(self, x_m: np.ndarray, v_mps: np.ndarray) -> np.ndarray:
        """Advance the gain by one sample for magnets at ``x_m`` [m] moving at ``v_mps`` [m/s]; the gain
        (batch, axes)."""
        over = self.usage(x_m, v_mps) - self.settings.usage_on
        k = self.kappa
        self.kappa = np.where(over > 0.0, np.maximum(0.0, k - over * self.attack), np.minimum(1.0, k + self.release))
        return self.kappa

    def parameters(self) -> np.ndarray:
        """The gain as numbers for a compiled loop: ``[usage_on, dt / attack_s, dt / release_s]``."""
        return np.array([self.settings.usage_on, self.attack, self.release], dtype=float)
