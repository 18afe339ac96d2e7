"""Synthetic OHT hand-unit acceleration references, and the displacement a testbed can reproduce.

The fab's recording (thesis Figure 3-10) is proprietary. :func:`oht_reference` builds a seeded stand-in
with what the thesis says of it: a gradual start as the vehicle speeds up and a first peak near 0.3 s
(Appendix D), then "mostly impact-type vibrations" with "no dominant frequency" (sections 4.1-4.2): each
track joint the vehicle rolls over rings the hoisted hand unit's suspension modes (7-14 Hz, where the
testbed's hand unit has its own: 10.8 Hz in eq 3.8, 9 Hz in eq 3.12) and its structure (15-40 Hz), over a broadband running floor and a small start-up sway on the hoist belts (2-4 Hz).

Why the displacement sits at 7-14 Hz: the open-loop peaks the thesis suppresses (~800 um of hand unit
with FOUP accelerations of several m/s^2, Table 4.2, Figures 4-9 to 4-12) are only consistent with motion
near 10 Hz (800 um at 3 Hz is 0.3 m/s^2), and only there can the inertial actuator act at all: cancelling
800 um takes ~12-16 N and 3-6 mm of stroke at 8-12 Hz on the twin, but 25 N and 70 mm at 3 Hz
(m (2 pi f)^2 x_stroke is 4 N at 3 Hz). A reference dominated by low-frequency sway would measure the
actuator's stroke, not the controller.

As Appendix D explains, a testbed shakes the hand unit in place, so the profile is high-passed at 1 Hz
(the vehicle's net travel removed); its displacement is then tapered to rest over the first and last
0.25 s, so that the acceleration is the exact second difference of a displacement a testbed can play
from rest and end at rest (zero mean, zero net velocity).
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


def _ring(t: np.ndarray, t0: float, f_hz: float, zeta: float, pulse_s: float) -> np.ndarray:
    """Displacement of one mode rung by a track joint, unit peak.

    The mode ``1 / (s^2 + 2 zeta w s + w^2)`` driven by one full sine cycle of base acceleration lasting
    ``pulse_s`` (the wheel over the joint: up and down again, no net velocity), from rest at ``t0``: it
    starts at rest and dies out at rest, with no DC content.
    """
    dt = t[1] - t[0]
    i0 = int(round(t0 / dt))
    tau = t[i0:] - t[i0]
    pulse = np.where(tau < pulse_s, np.sin(2 * np.pi * tau / pulse_s), 0.0)
    w = 2 * np.pi * f_hz
    b, a = signal.bilinear([-1.0], [1.0, 2 * zeta * w, w * w], fs=1.0 / dt)
    x = np.zeros_like(t)
    x[i0:] = signal.lfilter(b, a, pulse)
    peak = np.max(np.abs(x))
    return x / peak if peak > 0 else x  # a joint on the last samples has not rung yet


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
    # the jerk at the end of the start-up ramp rings the hand unit too: the first (and largest) peak
    joints = np.concatenate([[t_start], joints[joints > t_start + 0.05]])
    running_band = signal.butter(4, [3.0, 40.0], btype="bandpass", fs=fs_hz, output="sos")
    out = []
    for axis in axes:
        # displacement levels relative to the first peak: sway on the hoist belts 15 %, each joint rings a
        # suspension mode (20-80 %) and a structural one (1-3 %), running floor 1 %
        f_sw, z_sw = rng.uniform(2.2, 3.8), rng.uniform(0.04, 0.1)
        w_sw = 2 * np.pi * f_sw
        _, x_sway, _ = signal.lsim(signal.lti([-1.0], [1, 2 * z_sw * w_sw, w_sw**2]), a_vehicle, t)
        x_sway = _highpass(x_sway, dt)
        x = 0.15 * x_sway / np.max(np.abs(x_sway))
        for k, tj in enumerate(joints):
            for lo, hi, level in ((7.0, 14.0, 1.0 if k == 0 else rng.uniform(0.2, 0.8)),
                                  (15.0, 40.0, rng.uniform(0.01, 0.03))):
                f_m, z_m = np.exp(rng.uniform(np.log(lo), np.log(hi))), rng.uniform(0.05, 0.15)
                x += rng.choice([-1.0, 1.0]) * level * _ring(t, tj, f_m, z_m, rng.uniform(0.5, 1.0) / f_m)
        running = signal.sosfiltfilt(running_band, rng.standard_normal(len(t))) * np.clip(speed / max(speed.max(), 1e-9), 0, 1)
        x_run = displacement_from_acceleration(running, dt)
        x += 0.01 * x_run / np.max(np.abs(x_run))
        out.append(x)
    # Appendix D: the displacement high-passed at 1 Hz, then tapered to rest over the first and last
    # 0.25 s; the acceleration is its exact second difference (zero mean, zero net velocity)
    x = _highpass(np.column_stack(out), dt)
    x *= signal.windows.tukey(len(t), min(1.0, 0.5 / duration_s))[:, None]
    x *= (np.array([1.0, y_to_x])[:len(axes)] * hand_unit_peak_m / np.max(np.abs(x), axis=0))
    x[:2] = x[-2:] = 0.0  # at rest at both ends: the second difference then sums to exactly zero
    acc = _second_difference(x, dt)
    return t, acc
