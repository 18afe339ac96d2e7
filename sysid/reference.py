"""Synthetic OHT hand-unit acceleration references, and the displacement a testbed can reproduce.

The fab's recording (thesis Figure 3-10) is proprietary. :func:`oht_reference` builds a seeded stand-in
with what that recording shows: a gradual start as the vehicle speeds up, a first peak near 0.3 s as the
hoisted hand unit is jerked into motion and swings on its belts, track-joint impacts that ring the hand
unit's structural modes, and broadband running vibration growing with speed. As Appendix D
explains, a testbed shakes the hand unit in place, so the profile is high-passed at 1 Hz (the vehicle's
net travel removed); its displacement is then tapered to rest over the first and last 0.25 s, so that
the acceleration is the exact second difference of a displacement a testbed can play from rest and end
at rest (zero mean, zero net velocity).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from sysid.plant import InputError

#: Appendix D's high-pass: the testbed cannot follow the vehicle's net travel [Hz]
HIGHPASS_HZ = 1.0
#: open-loop peaks the thesis' experiments see (sections 4.2-4.3): hand-unit displacement [m]
HAND_UNIT_PEAK_M = 800e-6


def _highpass(x: np.ndarray, dt: float, f_hz: float = HIGHPASS_HZ) -> np.ndarray:
    sos = signal.butter(2, f_hz, btype="highpass", fs=1.0 / dt, output="sos")
    return signal.sosfiltfilt(sos, x, axis=0)


def displacement_from_acceleration(acc: np.ndarray, dt: float, highpass_hz: float = HIGHPASS_HZ) -> np.ndarray:
    """Displacement [m] whose second derivative is ``acc`` [m/s^2] within the pass band (Appendix D).

    Integrated in the frequency domain, ``X = -A / w^2``, with a zero-phase 2nd-order high-pass at
    ``highpass_hz`` (applied twice, once per integration) so that no DC or drift survives: the
    "designed displacement profile" of Figure D-1(a). Works column-wise.
    """
    a = np.asarray(acc, dtype=float)
    n = a.shape[0]
    pad = int(2 ** np.ceil(np.log2(2 * n)))
    w = 2 * np.pi * np.fft.rfftfreq(pad, dt)
    hp = (w / (2 * np.pi * highpass_hz)) ** 4 / (1 + (w / (2 * np.pi * highpass_hz)) ** 4)  # |butter2 hp|^2
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.where(w > 0, -hp / w**2, 0.0)
    spec = np.fft.rfft(a - a.mean(axis=0), n=pad, axis=0)
    shape = (-1,) + (1,) * (a.ndim - 1)
    return np.fft.irfft(spec * gain.reshape(shape), n=pad, axis=0)[:n]


def _impact(t: np.ndarray, t0: float, f_hz: float, zeta: float) -> np.ndarray:
    """Displacement of one track-joint impact ringing a structural mode, unit peak acceleration.

    ``x = e^(-zeta w tau) (1 - cos(w tau)) / w^2`` for ``tau = t - t0 >= 0``: it starts at rest and dies
    out at rest, so no impact leaves a net velocity (the hand unit does not walk away from its track).
    """
    w = 2 * np.pi * f_hz
    tau = np.clip(t - t0, 0.0, None)
    return np.where(t >= t0, np.exp(-zeta * w * tau) * (1 - np.cos(w * tau)) / w**2, 0.0)


def _second_difference(x: np.ndarray, dt: float) -> np.ndarray:
    a = np.zeros_like(x)
    a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
    return a


def oht_reference(seed: int = 0, *, duration_s: float = 4.0, fs_hz: float = 1000.0, axes: str = "xy",
                  hand_unit_peak_m: float = HAND_UNIT_PEAK_M, y_to_x: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Seeded synthetic hand-unit acceleration of an OHT vehicle starting and running over track joints.

    Parameters
    ----------
    seed : int
        Same seed, same profile.
    duration_s : float
        Length [s] (>= 1.5).
    fs_hz : float
        Sample rate [Hz].
    axes : {"x", "xy"}
        X = travel direction; Y = lateral.
    hand_unit_peak_m : float
        Scale: peak of the X displacement the profile implies (:func:`displacement_from_acceleration`);
        the thesis' open-loop hand unit moves ~800 um.
    y_to_x : float
        Y displacement peak relative to X.

    Returns
    -------
    t : ndarray
        Time [s], from 0.
    acc : ndarray
        ``(n, len(axes))`` acceleration [m/s^2], zero mean, high-passed at 1 Hz.
    """
    if axes not in ("x", "xy"):
        raise InputError(f"axes {axes!r} must be x or xy")
    if not (np.isfinite(hand_unit_peak_m) and hand_unit_peak_m > 0 and np.isfinite(y_to_x) and y_to_x > 0):
        raise InputError(f"reference hand-unit peak {hand_unit_peak_m} m and Y/X ratio {y_to_x} must be > 0")
    if not duration_s >= 1.5 or not fs_hz >= 200:
        raise InputError(f"reference duration {duration_s} s must be >= 1.5 and fs {fs_hz} Hz >= 200")
    rng = np.random.default_rng(seed)
    dt = 1.0 / fs_hz
    t = np.arange(int(round(duration_s * fs_hz))) * dt
    t_start = 0.3 + rng.uniform(-0.03, 0.03)
    # vehicle speeds up: jerk-limited ramp of its acceleration (rise ~0.25 s), held, then eased
    a_vehicle = rng.uniform(1.5, 2.5) * np.clip((t - t_start + 0.25) / 0.25, 0, 1) ** 2
    speed = np.cumsum(a_vehicle) * dt
    # track joints: spacing in metres passed at the current speed -> impact times
    distance = np.cumsum(speed) * dt
    marks = np.cumsum(rng.uniform(0.25, 0.45, 64)) - 0.2  # joint positions along the track [m]
    joints = t[np.searchsorted(distance, marks[marks < distance[-1]])]
    # the jerk at the end of the start-up ramp rings the structure too: the first peak, near 0.3 s
    joints = np.concatenate([[t_start], joints[joints > t_start + 0.05]])
    out = []
    for axis in axes:
        # the hand unit swings on its hoist belts (2-4 Hz) when the vehicle jerks it into motion:
        # its displacement relative to the vehicle, -1 / (s^2 + 2 zeta w s + w^2) times the vehicle's
        # acceleration (the vehicle's own travel is what a testbed cannot, and need not, reproduce)
        f_sw, z_sw = rng.uniform(2.2, 3.8), rng.uniform(0.04, 0.1)
        w_sw = 2 * np.pi * f_sw
        _, x_sway, _ = signal.lsim(signal.lti([-1.0], [1, 2 * z_sw * w_sw, w_sw**2]), a_vehicle, t)
        x = _highpass(x_sway, dt)
        x *= (1.0 if axis == "x" else rng.uniform(0.3, 0.6)) / np.max(np.abs(_second_difference(x, dt)))
        # levels relative to the sway's peak acceleration: joints ring the hand unit's structural modes
        # harder (short, 12-30 Hz), running vibration is a broadband floor growing with speed
        for tj in joints:
            f_m, z_m = rng.uniform(12.0, 30.0), rng.uniform(0.03, 0.08)
            x += rng.choice([-1.0, 1.0]) * rng.uniform(3.0, 6.0) * _impact(t, tj, f_m, z_m)
        sos = signal.butter(4, [3.0, 40.0], btype="bandpass", fs=fs_hz, output="sos")
        running = signal.sosfiltfilt(sos, rng.standard_normal(len(t))) * np.clip(speed / max(speed.max(), 1e-9), 0, 1)
        x += displacement_from_acceleration(0.4 * running / np.std(running), dt)
        out.append(x)
    # Appendix D: the displacement high-passed at 1 Hz, then tapered to rest over the first and last
    # 0.25 s; the acceleration is its exact second difference (zero mean, zero net velocity)
    x = _highpass(np.column_stack(out), dt)
    x *= signal.windows.tukey(len(t), min(1.0, 0.5 / duration_s))[:, None]
    x *= (np.array([1.0, y_to_x])[:len(axes)] * hand_unit_peak_m / np.max(np.abs(x), axis=0))
    x[:2] = x[-2:] = 0.0  # at rest at both ends: the second difference then sums to exactly zero
    acc = _second_difference(x, dt)
    return t, acc
